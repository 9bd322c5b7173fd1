// Independent check of HumanPT recordings with the upstream MCAP and OMG IDL libraries:
//   node check_recording.mjs <expected.json> <file.mcap>...
// For each file: the summary (statistics, schemas, channels, chunk indexes, metadata and
// attachment indexes) must describe the file; every Message Index must point at the messages of
// its chunk; every message of every channel is decoded from the schema embedded in the file and
// must equal the values the C++ side published (expected.json). Exit 0 pass, 1 fail, 77 skip.
import assert from "node:assert/strict";
import fs from "node:fs";

let mcap, omgidlParser, omgidlSerialization, zstd, lz4;
try {
  mcap = await import("@mcap/core");
  omgidlParser = (await import("@foxglove/omgidl-parser")).default;
  omgidlSerialization = (await import("@foxglove/omgidl-serialization")).default;
  zstd = (await import("@foxglove/wasm-zstd")).default;
  lz4 = (await import("@foxglove/wasm-lz4")).default;
} catch (e) {
  console.log(`SKIP: npm packages missing in tests/system/mcap_js (run tools/setup.sh --with-test-tools): ${e.message}`);
  process.exit(77);
}
await zstd.isLoaded;
await lz4.isLoaded;

const decompressHandlers = {
  zstd: (buf, size) => zstd.decompress(buf, Number(size)),
  lz4: (buf, size) => lz4(buf, Number(size)),
};

// Canonical form of decoded values (see hpt/recorder_testing/session.h, ExpectedJson).
function numberList(a) {
  if (a.length > 64) {
    let sum = 0;
    let h = 2166136261;
    for (const x of a) {
      const b = Number(x) & 0xff;
      sum += b;
      h = Math.imul(h ^ b, 16777619) >>> 0;
    }
    return { length: a.length, sum, fnv1a32: h };
  }
  return a.map((x) => (typeof x === "bigint" ? x.toString() : x));
}
function canon(v) {
  if (typeof v === "bigint") return v.toString();
  if (ArrayBuffer.isView(v)) return numberList(Array.from(v));
  if (Array.isArray(v)) {
    if (v.every((x) => typeof x === "number" || typeof x === "bigint")) return numberList(v);
    return v.map(canon);
  }
  if (v !== null && typeof v === "object") {
    const o = {};
    for (const k of Object.keys(v)) o[k] = canon(v[k]);
    return o;
  }
  return v;
}

function u64(view, at) {
  return view.getBigUint64(at, true);
}

async function checkFile(path, expected) {
  const bytes = new Uint8Array(fs.readFileSync(path));
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
  };
  const reader = await mcap.McapIndexedReader.Initialize({ readable, decompressHandlers });
  const exp = expected.messages;

  // Summary.
  const stats = reader.statistics;
  assert.ok(stats, "Statistics record present");
  assert.equal(stats.messageCount, BigInt(exp.length), "message count");
  const topics = [...new Set(exp.map((m) => m.topic))];
  assert.equal(reader.channelsById.size, topics.length, "one channel per topic");
  assert.equal(stats.channelCount, topics.length);
  assert.equal(stats.schemaCount, new Set(exp.map((m) => m.type)).size);
  assert.equal(stats.chunkCount, reader.chunkIndexes.length);
  assert.ok(reader.chunkIndexes.length > 1, "several chunks");
  assert.equal(stats.messageStartTime, BigInt(exp.map((m) => BigInt(m.log_time)).reduce((a, b) => (a < b ? a : b))));
  assert.equal(stats.messageEndTime, BigInt(exp.map((m) => BigInt(m.log_time)).reduce((a, b) => (a > b ? a : b))));
  for (const [id, ch] of reader.channelsById) {
    const n = exp.filter((m) => m.topic === ch.topic).length;
    assert.equal(stats.channelMessageCounts.get(id), BigInt(n), `channel ${ch.topic} count`);
    assert.equal(ch.messageEncoding, "cdr");
    const schema = reader.schemasById.get(ch.schemaId);
    assert.ok(schema, `schema of ${ch.topic}`);
    assert.equal(schema.encoding, "omgidl");
    assert.equal(ch.metadata.get("dds_type"), schema.name);
    assert.ok(ch.metadata.has("qos"));
  }
  assert.equal(reader.metadataIndexes.length, 1);
  assert.equal(reader.attachmentIndexes.length, expected.attachments.length);
  assert.ok(reader.summaryOffsetsByOpcode.size >= 4, "summary offsets");
  assert.ok(reader.dataSectionCrc !== undefined && reader.dataSectionCrc !== 0, "DataEnd carries a CRC");

  // Chunk and Message Index records, read linearly by the upstream stream reader (CRCs checked).
  const stream = new mcap.McapStreamReader({ includeChunks: true, decompressHandlers, validateCrcs: true });
  stream.append(bytes);
  let chunk = null;
  let chunkCount = 0;
  let indexed = 0;
  for (let rec; (rec = stream.nextRecord()); ) {
    if (rec.type === "Chunk") {
      ++chunkCount;
      chunk =
        rec.compression === ""
          ? rec.records
          : decompressHandlers[rec.compression](rec.records, rec.uncompressedSize);
    } else if (rec.type === "MessageIndex") {
      assert.ok(chunk, "MessageIndex follows a chunk");
      const cv = new DataView(chunk.buffer, chunk.byteOffset, chunk.byteLength);
      for (const [logTime, offset] of rec.records) {
        const at = Number(offset);
        assert.equal(chunk[at], 0x05, `index entry points at a Message record (chunk ${chunkCount})`);
        assert.equal(cv.getUint16(at + 9, true), rec.channelId, "index entry has its channel");
        assert.equal(u64(cv, at + 9 + 2 + 4), logTime, "index entry has the message's log time");
        ++indexed;
      }
    }
  }
  assert.ok(stream.done(), "the stream reader consumed the whole file");
  assert.equal(chunkCount, reader.chunkIndexes.length, "one chunk index per chunk");
  assert.equal(indexed, exp.length, "every message is indexed");
  for (const ci of reader.chunkIndexes) {
    assert.equal(bytes[Number(ci.chunkStartOffset)], 0x06, "chunk index points at a Chunk");
    for (const [channelId, off] of ci.messageIndexOffsets) {
      assert.equal(bytes[Number(off)], 0x07, "message index offset points at a MessageIndex");
      assert.equal(view.getUint16(Number(off) + 9, true), channelId);
    }
  }

  // Every message, decoded from the schema embedded in the file.
  const readers = new Map();
  const byKey = new Map(exp.map((m) => [`${m.topic}#${m.sequence}`, m]));
  let count = 0;
  let last = 0n;
  for await (const msg of reader.readMessages({ validateCrcs: true })) {
    const ch = reader.channelsById.get(msg.channelId);
    const schema = reader.schemasById.get(ch.schemaId);
    let r = readers.get(schema.id);
    if (!r) {
      const defs = omgidlParser.parseIDL(new TextDecoder().decode(schema.data));
      r = new omgidlSerialization.MessageReader(schema.name, defs);
      readers.set(schema.id, r);
    }
    const want = byKey.get(`${ch.topic}#${msg.sequence}`);
    assert.ok(want, `unexpected message ${ch.topic} #${msg.sequence}`);
    assert.equal(schema.name, want.type);
    assert.equal(msg.logTime.toString(), want.log_time);
    assert.equal(msg.publishTime.toString(), want.publish_time);
    assert.ok(msg.logTime >= last, "indexed reading in log time order");
    last = msg.logTime;
    assert.deepStrictEqual(canon(r.readMessage(msg.data)), want.value, `${ch.topic} #${msg.sequence} decoded values`);
    ++count;
  }
  assert.equal(count, exp.length, "every message read back");

  // Session metadata and calibration attachments.
  const metas = [];
  for await (const m of reader.readMetadata({ name: "hpt.session" })) metas.push(m);
  assert.equal(metas.length, 1);
  assert.deepStrictEqual(Object.fromEntries(metas[0].metadata), expected.metadata.values);
  const atts = [];
  for await (const a of reader.readAttachments({ validateCrcs: true })) atts.push(a);
  assert.deepStrictEqual(
    atts.map((a) => ({ name: a.name, media_type: a.mediaType, size: a.data.length })),
    expected.attachments,
  );
  return { count, chunks: chunkCount, bytes: bytes.length };
}

const [expectedPath, ...files] = process.argv.slice(2);
if (!expectedPath || files.length === 0) {
  console.error("usage: node check_recording.mjs <expected.json> <file.mcap>...");
  process.exit(2);
}
const expected = JSON.parse(fs.readFileSync(expectedPath, "utf8"));
let failed = false;
for (const f of files) {
  try {
    const r = await checkFile(f, expected);
    console.log(`ok   ${f}: ${r.count} messages in ${r.chunks} chunks, ${r.bytes} bytes, all decoded values equal`);
  } catch (e) {
    failed = true;
    console.log(`FAIL ${f}: ${e.stack ?? e}`);
  }
}
process.exit(failed ? 1 : 0);
