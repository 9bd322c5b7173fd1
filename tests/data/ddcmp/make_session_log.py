#!/usr/bin/env python3
"""Writes session.hex and session.expected: a DDCMP byte log of an ALTER start-up and a few
cycles as a host would read them, with reads that split frames, 0xFF fill, garbage between
frames, a message with a bad data CRC and a header with a bad CRC. Written independently of the
C++ codec (CRC-16/ARC bit by bit, frame layout from docs/alter-link.md section 1) so that the
decoder test compares against separate truth.

session.hex: one read() per line, bytes in hex; '#' starts a comment.
session.expected: one decoder event per line:
  control TYPE resp=R num=N | data num=N resp=R len=L first=XX | header_crc | data_crc num=N
Run: python3 make_session_log.py  (in this folder)."""
import random
import struct


def crc16_arc(data, crc=0):
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ 0xA001 if crc & 1 else crc >> 1
    return crc


def control(typ, sub=0, flags=0x40, resp=0, num=0, addr=1):
    h = bytes([0x05, typ, (sub & 0x3F) | flags, resp, num, addr])
    return h + struct.pack('<H', crc16_arc(h))


def data(payload, resp, num, flags=0xC0, addr=1):
    n = len(payload)
    h = bytes([0x81, n & 0xFF, ((n >> 8) & 0x3F) | flags, resp, num, addr])
    return h + struct.pack('<H', crc16_arc(h)) + payload + struct.pack('<H', crc16_arc(payload))


def status(cycle, joints_mdeg, pose):
    return struct.pack('<HH6i6i', cycle, 0x0003, *joints_mdeg, *pose)


TYPES = {1: 'ACK', 2: 'NAK', 3: 'REP', 6: 'STRT', 7: 'STACK'}
rng = random.Random(4)
reads = []      # (comment, [chunks])
expected = []


def note_control(typ, resp=0, num=0):
    expected.append(f'control {TYPES[typ]} resp={resp} num={num}')


def note_data(payload, num, resp):
    expected.append(f'data num={num} resp={resp} len={len(payload)} first={payload[0]:02X}')


# Start-up as the host sees it: STACK answering its STRT, after fill bytes.
f = control(7)
reads.append(('fill, then STACK in one read', [b'\xff\xff\xff' + f]))
note_control(7)
# STATUS 1 split across three reads.
s1 = status(1, [0, 30000, 60000, 0, 45000, 0], [80012, 19000, 52000, 180000, 45000, 0])
m = data(s1, resp=0, num=1)
reads.append(('STATUS NUM 1 split in three reads (inside the header, inside the data)', [m[:5], m[5:30], m[30:]]))
note_data(s1, 1, 0)
# Garbage between frames, then an ACK of our correction 1, then fill.
g = bytes(rng.choice([b for b in range(256) if b not in (0x81, 0x05, 0xFF)]) for _ in range(11))
reads.append(('11 garbage bytes, ACK RESP 1, fill', [g + control(1, resp=1) + b'\xff\xff']))
note_control(1, resp=1)
# STATUS 2 with one data byte flipped: a data CRC error for NUM 2 (the host NAKs, reason 2).
s2 = status(2, [10, 30010, 60000, 0, 45000, 0], [80100, 19000, 52000, 180000, 45000, 0])
bad = bytearray(data(s2, resp=1, num=2))
bad[8 + 20] ^= 0x10
reads.append(('STATUS NUM 2 with a flipped data byte', [bytes(bad)]))
expected.append('data_crc num=2')
# A header whose CRC is wrong, directly followed (inside its 8 bytes) by a good REP.
rep = control(3, num=1)
broken = bytes([0x81, 0x34, 0xC0, 0x01, 0x03, 0x01])  # CRC missing: the REP's bytes take its place
reads.append(('a cut-off data header (no CRC), a REP inside its 8 bytes', [broken + rep]))
expected.append('header_crc')
note_control(3, num=1)
# The retransmitted STATUS 2, one byte per read for its header.
m2 = data(s2, resp=1, num=2)
reads.append(('STATUS NUM 2 retransmitted, header byte by byte', [bytes([b]) for b in m2[:8]] + [m2[8:]]))
note_data(s2, 2, 1)
# NAK reason 3 (REP response) and STATUS 3 in the same read, separated by fill.
s3 = status(3, [20, 30020, 60000, 0, 45000, 0], [80200, 19000, 52000, 180000, 45000, 0])
reads.append(('NAK reason 3 RESP 2, fill, STATUS NUM 3', [control(2, sub=3, resp=2) + b'\xff' + data(s3, resp=2, num=3)]))
expected.append('control NAK resp=2 num=0')
note_data(s3, 3, 2)

with open('session.hex', 'w') as out:
    out.write('# DDCMP session log written by make_session_log.py: one read() per line, hex bytes.\n')
    for comment, chunks in reads:
        out.write(f'# {comment}\n')
        for c in chunks:
            out.write(' '.join(f'{b:02X}' for b in c) + '\n')
with open('session.expected', 'w') as out:
    out.write('# decoder events expected from session.hex (make_session_log.py)\n')
    for e in expected:
        out.write(e + '\n')
