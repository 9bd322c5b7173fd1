#include "hpt/framework/security.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <memory>
#include <optional>
#include <sstream>
#include <string_view>
#include <tuple>

namespace hpt::framework {

namespace {

struct BioFree {
  void operator()(BIO* b) const { BIO_free_all(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct PkeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
struct StoreFree {
  void operator()(X509_STORE* s) const { X509_STORE_free(s); }
};
struct StoreCtxFree {
  void operator()(X509_STORE_CTX* c) const { X509_STORE_CTX_free(c); }
};
struct Pkcs7Free {
  void operator()(PKCS7* p) const { PKCS7_free(p); }
};
using BioPtr = std::unique_ptr<BIO, BioFree>;
using X509Ptr = std::unique_ptr<X509, X509Free>;
using PkeyPtr = std::unique_ptr<EVP_PKEY, PkeyFree>;
using StorePtr = std::unique_ptr<X509_STORE, StoreFree>;

std::string Quoted(const std::string& path) { return "'" + path + "'"; }

// The oldest queued OpenSSL error as text (empty if none); clears the queue.
std::string TakeOpenSslError() {
  const unsigned long code = ERR_get_error();
  ERR_clear_error();
  if (code == 0) return {};
  char text[256];
  ERR_error_string_n(code, text, sizeof(text));
  return text;
}

std::string BioText(BIO* bio) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio, &data);
  return n > 0 ? std::string(data, static_cast<std::size_t>(n)) : std::string();
}

// A name as `openssl x509 -nameopt RFC2253` prints it, the form permissions grants use.
std::string NameRfc2253(const X509_NAME* name) {
  BioPtr bio(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(bio.get(), name, 0, XN_FLAG_RFC2253);
  return BioText(bio.get());
}

std::string TimeText(const ASN1_TIME* t) {
  BioPtr bio(BIO_new(BIO_s_mem()));
  ASN1_TIME_print(bio.get(), t);
  return BioText(bio.get());
}

X509Ptr LoadCertificate(const std::string& path) {
  BioPtr bio(BIO_new_file(path.c_str(), "r"));
  if (!bio) return nullptr;
  return X509Ptr(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
}

// A store holding one CA certificate.
StorePtr StoreOf(X509* ca, unsigned long flags) {
  StorePtr store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  if (flags != 0) X509_STORE_set_flags(store.get(), flags);
  return store;
}

// The document inside an S/MIME signed file, if it verifies against `ca` (as Fast DDS reads it:
// text mode); otherwise the reason in `why`.
std::optional<std::string> VerifySigned(const std::string& path, X509* ca, const std::string& ca_path, std::string* why) {
  BioPtr in(BIO_new_file(path.c_str(), "r"));
  if (!in) {
    *why = "cannot be opened";
    return std::nullopt;
  }
  BIO* raw_content = nullptr;
  std::unique_ptr<PKCS7, Pkcs7Free> p7(SMIME_read_PKCS7(in.get(), &raw_content));
  BioPtr content(raw_content);
  if (!p7) {
    *why = "is not an S/MIME signed document (" + TakeOpenSslError() + ")";
    return std::nullopt;
  }
  StorePtr store = StoreOf(ca, 0);
  BioPtr out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
    *why = "does not verify against the permissions CA " + Quoted(ca_path) + " (" + TakeOpenSslError() + ")";
    return std::nullopt;
  }
  return BioText(out.get());
}

// The trimmed text of the first <tag>...</tag> in xml[from, to), empty if none.
std::string Element(const std::string& xml, std::string_view tag, std::size_t from, std::size_t to) {
  const std::string open = "<" + std::string(tag) + ">";
  const std::string close = "</" + std::string(tag) + ">";
  const std::size_t at = xml.find(open, from);
  if (at == std::string::npos || at >= to) return {};
  const std::size_t begin = at + open.size();
  const std::size_t end = xml.find(close, begin);
  if (end == std::string::npos || end > to) return {};
  const std::string s = xml.substr(begin, end - begin);
  const auto first = s.find_first_not_of(" \t\r\n");
  const auto last = s.find_last_not_of(" \t\r\n");
  return first == std::string::npos ? std::string() : s.substr(first, last - first + 1);
}

// One <grant> of a permissions document.
struct Grant {
  std::string subject_name;
  std::string not_before;  // xs:dateTime as written, e.g. 2026-12-19T05:00:00
  std::string not_after;
};

std::vector<Grant> Grants(const std::string& xml) {
  std::vector<Grant> out;
  std::size_t at = 0;
  while ((at = xml.find("<grant", at)) != std::string::npos) {
    std::size_t end = xml.find("</grant>", at);
    if (end == std::string::npos) end = xml.size();
    out.push_back(Grant{Element(xml, "subject_name", at, end), Element(xml, "not_before", at, end),
                        Element(xml, "not_after", at, end)});
    at = end;
  }
  return out;
}

// A grant date as Fast DDS 2.9 reads it (std::get_time "%Y-%m-%dT%T", then mktime: local time).
std::optional<std::time_t> GrantTime(const std::string& text) {
  std::tm tm{};
  std::istringstream in(text);
  in >> std::get_time(&tm, "%Y-%m-%dT%T");
  if (in.fail()) return std::nullopt;
  tm.tm_isdst = -1;
  return std::mktime(&tm);
}

std::string Absolute(const std::string& path) {
  std::error_code ec;
  const auto abs = std::filesystem::absolute(path, ec);
  return ec ? path : abs.lexically_normal().string();
}

// A certificate's validity now, or a problem ("has expired ..." / "is not yet valid ...").
std::optional<std::string> ValidityProblem(X509* cert) {
  const ASN1_TIME* not_before = X509_get0_notBefore(cert);
  const ASN1_TIME* not_after = X509_get0_notAfter(cert);
  if (X509_cmp_current_time(not_before) > 0) return "is not yet valid (notBefore " + TimeText(not_before) + ")";
  if (X509_cmp_current_time(not_after) < 0) return "has expired (notAfter " + TimeText(not_after) + ")";
  return std::nullopt;
}

SecurityFiles Resolve(const SecurityConfig& c, ConfigProblems* p) {
  const std::filesystem::path keystore(c.keystore);
  const std::filesystem::path enclave = keystore / "enclaves" / c.enclave;
  auto pick = [&](const std::string& explicit_path, const char* field, bool from_enclave, const char* file) {
    if (!explicit_path.empty()) return Absolute(explicit_path);
    if (c.keystore.empty()) {
      p->Add(field, "no file given and no keystore to take it from (set keystore, or " + std::string(field) + ")");
      return std::string();
    }
    if (from_enclave && c.enclave.empty()) {
      p->Add(field, "no file given and no enclave to take it from (set enclave, or " + std::string(field) + ")");
      return std::string();
    }
    return Absolute(((from_enclave ? enclave : keystore) / file).string());
  };
  SecurityFiles f;
  f.identity_ca = pick(c.identity_ca, "identity_ca", false, "ca.cert.pem");
  f.permissions_ca = pick(c.permissions_ca, "permissions_ca", false, "ca.cert.pem");
  f.governance = pick(c.governance, "governance", false, "governance.p7s");
  f.certificate = pick(c.certificate, "certificate", true, "cert.pem");
  f.private_key = pick(c.private_key, "private_key", true, "key.pem");
  f.permissions = pick(c.permissions, "permissions", true, "permissions.p7s");
  return f;
}

}  // namespace

Expected<std::string> CaSubjectOneLine(const std::string& path) {
  X509Ptr ca = LoadCertificate(path);
  ERR_clear_error();
  if (!ca) return MakeError(ErrorCode::kInvalidConfig, "file " + Quoted(path) + " is not a readable PEM certificate");
  char* text = X509_NAME_oneline(X509_get_subject_name(ca.get()), nullptr, 0);
  if (text == nullptr) return MakeError(ErrorCode::kInvalidConfig, "certificate " + Quoted(path) + " has no printable subject");
  std::string out(text);
  OPENSSL_free(text);
  return out;
}

std::vector<std::pair<std::string, std::string>> SecurityFiles::Named() const {
  return {{"identity_ca", identity_ca}, {"permissions_ca", permissions_ca}, {"governance", governance},
          {"certificate", certificate}, {"private_key", private_key},       {"permissions", permissions}};
}

Expected<SecurityFiles> SecurityConfig::ResolveFiles() const {
  ConfigProblems p;
  SecurityFiles files = Resolve(*this, &p);
  HPT_TRY(p.ToStatus("security"));
  return files;
}

Status SecurityConfig::Validate() const {
  if (!enabled) return Ok();
  ConfigProblems p;
  const SecurityFiles f = Resolve(*this, &p);
  if (!p.empty()) return p.ToStatus("security");
  if (!keystore.empty() && !std::filesystem::is_directory(keystore)) {
    p.Add("keystore", "directory " + Quoted(Absolute(keystore)) + " does not exist (make it with hpt_keys create-keystore)");
  }
  bool all_readable = true;
  for (const auto& [field, path] : f.Named()) {
    std::error_code ec;
    const bool exists = std::filesystem::is_regular_file(path, ec);
    const bool readable = exists && std::ifstream(path).good();
    if (!readable) all_readable = false;
    p.Check(exists, field, "file " + Quoted(path) + " does not exist");
    p.Check(!exists || readable, field, "file " + Quoted(path) + " cannot be read");
  }
  if (!all_readable) return p.ToStatus("security");

  X509Ptr identity_ca_cert = LoadCertificate(f.identity_ca);
  X509Ptr permissions_ca_cert = LoadCertificate(f.permissions_ca);
  X509Ptr cert = LoadCertificate(f.certificate);
  p.Check(identity_ca_cert != nullptr, "identity_ca", "file " + Quoted(f.identity_ca) + " is not a PEM certificate");
  p.Check(permissions_ca_cert != nullptr, "permissions_ca", "file " + Quoted(f.permissions_ca) + " is not a PEM certificate");
  p.Check(cert != nullptr, "certificate", "file " + Quoted(f.certificate) + " is not a PEM certificate");
  ERR_clear_error();

  for (auto [field, path, x] : {std::tuple{"identity_ca", f.identity_ca, identity_ca_cert.get()},
                                std::tuple{"permissions_ca", f.permissions_ca, permissions_ca_cert.get()},
                                std::tuple{"certificate", f.certificate, cert.get()}}) {
    if (x == nullptr) continue;
    if (auto problem = ValidityProblem(x)) p.Add(field, "certificate " + Quoted(path) + " " + *problem);
  }

  if (cert && identity_ca_cert) {
    // The chain alone (times are checked above, with their own message).
    StorePtr store = StoreOf(identity_ca_cert.get(), X509_V_FLAG_NO_CHECK_TIME);
    std::unique_ptr<X509_STORE_CTX, StoreCtxFree> ctx(X509_STORE_CTX_new());
    X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr);
    if (X509_verify_cert(ctx.get()) != 1) {
      p.Add("certificate", "certificate " + Quoted(f.certificate) + " (issuer '" + NameRfc2253(X509_get_issuer_name(cert.get())) +
                               "') is not signed by the identity CA " + Quoted(f.identity_ca) + " ('" +
                               NameRfc2253(X509_get_subject_name(identity_ca_cert.get())) + "'): " +
                               X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get())));
    }
    ERR_clear_error();
  }

  {
    BioPtr bio(BIO_new_file(f.private_key.c_str(), "r"));
    PkeyPtr key(bio ? PEM_read_bio_PrivateKey(bio.get(), nullptr, nullptr, nullptr) : nullptr);
    if (!key) {
      p.Add("private_key", "file " + Quoted(f.private_key) + " is not an unencrypted PEM private key (" + TakeOpenSslError() + ")");
    } else if (cert && X509_check_private_key(cert.get(), key.get()) != 1) {
      p.Add("private_key", "key " + Quoted(f.private_key) + " is not the key of certificate " + Quoted(f.certificate));
    }
    ERR_clear_error();
  }

  if (permissions_ca_cert) {
    std::string why;
    if (!VerifySigned(f.governance, permissions_ca_cert.get(), f.permissions_ca, &why)) {
      p.Add("governance", "file " + Quoted(f.governance) + " " + why);
    }
    const auto permissions_xml = VerifySigned(f.permissions, permissions_ca_cert.get(), f.permissions_ca, &why);
    if (!permissions_xml) {
      p.Add("permissions", "file " + Quoted(f.permissions) + " " + why);
    } else if (cert) {
      const std::string subject = NameRfc2253(X509_get_subject_name(cert.get()));
      const auto grants = Grants(*permissions_xml);
      const Grant* grant = nullptr;
      std::string list;
      for (const auto& g : grants) {
        if (grant == nullptr && g.subject_name == subject) grant = &g;
        list += (list.empty() ? "'" : ", '") + g.subject_name + "'";
      }
      p.Check(grant != nullptr, "permissions",
              "file " + Quoted(f.permissions) + " grants subject_name " + (list.empty() ? std::string("none") : list) +
                  ", not the subject '" + subject + "' of certificate " + Quoted(f.certificate));
      if (grant != nullptr) {
        const auto not_before = GrantTime(grant->not_before);
        const auto not_after = GrantTime(grant->not_after);
        const std::time_t now = std::time(nullptr);
        const std::string where = "file " + Quoted(f.permissions) + ": the grant of '" + subject + "' ";
        if (!not_before || !not_after) {
          p.Add("permissions", where + "has no readable validity (not_before '" + grant->not_before + "', not_after '" +
                                   grant->not_after + "', YYYY-MM-DDThh:mm:ss)");
        } else if (now < *not_before) {
          p.Add("permissions", where + "is not yet valid (not_before " + grant->not_before + ", local time)");
        } else if (now > *not_after) {
          p.Add("permissions", where + "has expired (not_after " + grant->not_after + ", local time)");
        }
      }
    }
  }
  return p.ToStatus("security");
}

std::vector<std::pair<std::string, std::string>> SecurityProperties(const SecurityFiles& files) {
  const std::string auth = "dds.sec.auth.builtin.PKI-DH.";
  const std::string access = "dds.sec.access.builtin.Access-Permissions.";
  auto uri = [](const std::string& path) { return "file://" + path; };
  return {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {auth + "identity_ca", uri(files.identity_ca)},
      {auth + "identity_certificate", uri(files.certificate)},
      {auth + "private_key", uri(files.private_key)},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {access + "permissions_ca", uri(files.permissions_ca)},
      {access + "governance", uri(files.governance)},
      {access + "permissions", uri(files.permissions)},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
}

}  // namespace hpt::framework
