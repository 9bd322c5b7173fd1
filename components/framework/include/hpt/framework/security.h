#pragma once
/// @file
/// DDS Security of a participant (OMG DDS-Security 1.1 with Fast DDS's builtin plugins PKI-DH,
/// Access-Permissions and AES-GCM-GMAC; docs/architecture.md section 6). The files come from
/// `tools/hpt_keys`: a keystore (one CA for identities and permissions, the signed governance
/// document) and one enclave per participant (its key, certificate and signed permissions).
///
/// Fast DDS reports any problem with these files only as "Cannot create participant due to
/// initialization error"; SecurityConfig::Validate checks them first with OpenSSL and names the
/// field, the file and what is wrong.

#include <string>
#include <utility>
#include <vector>

#include "hpt/core/config.h"
#include "hpt/core/expected.h"

namespace hpt::framework {

/// The absolute paths of the seven files a secured participant reads.
struct SecurityFiles {
  std::string identity_ca;     ///< CA certificate that signed every participant's certificate (PEM)
  std::string permissions_ca;  ///< CA certificate that signed governance and permissions (PEM)
  std::string governance;      ///< signed governance document (S/MIME, .p7s)
  std::string certificate;     ///< this participant's identity certificate (PEM)
  std::string private_key;     ///< this participant's private key (PEM, unencrypted)
  std::string permissions;     ///< this participant's signed permissions document (S/MIME, .p7s)

  /// (field name, path) for each file, in the order above; field names as in SecurityConfig.
  std::vector<std::pair<std::string, std::string>> Named() const;
};

/// The `security` section of a ParticipantConfig. Off by default: a participant without it is
/// exactly the unsecured participant of before.
///
/// With `keystore` and `enclave` set, the files are those `tools/hpt_keys` lays out:
///   identity_ca = permissions_ca = <keystore>/ca.cert.pem, governance = <keystore>/governance.p7s,
///   certificate = <keystore>/enclaves/<enclave>/cert.pem, private_key = .../key.pem,
///   permissions = .../permissions.p7s.
/// Each explicit file field, when not empty, replaces its keystore default (then `keystore` and
/// `enclave` may be empty if every file is given). Relative paths are taken from the working
/// directory.
struct SecurityConfig {
  /// Turn DDS Security on for this participant.
  bool enabled = false;
  /// A keystore directory made by `hpt_keys create-keystore`.
  std::string keystore;
  /// An enclave of the keystore, made by `hpt_keys create-enclave` (its directory name).
  std::string enclave;
  /// Explicit files (empty: from keystore and enclave), see SecurityFiles.
  std::string identity_ca;
  std::string permissions_ca;
  std::string governance;
  std::string certificate;
  std::string private_key;
  std::string permissions;

  template <typename A>
  void Serialize(A* a) {
    a->Visit("enabled", &enabled);
    a->Visit("keystore", &keystore);
    a->Visit("enclave", &enclave);
    a->Visit("identity_ca", &identity_ca);
    a->Visit("permissions_ca", &permissions_ca);
    a->Visit("governance", &governance);
    a->Visit("certificate", &certificate);
    a->Visit("private_key", &private_key);
    a->Visit("permissions", &permissions);
  }

  /// Security on with the files of `enclave` in `keystore`; off (the default config) when
  /// `keystore` is empty.
  static SecurityConfig FromKeystore(const std::string& keystore, const std::string& enclave) {
    SecurityConfig c;
    c.enabled = !keystore.empty();
    if (c.enabled) {
      c.keystore = keystore;
      c.enclave = enclave;
    }
    return c;
  }

  /// The files to use, absolute. Errors (kInvalidConfig): a file that has neither an explicit
  /// path nor a keystore (and enclave) to take it from, naming the field.
  Expected<SecurityFiles> ResolveFiles() const;

  /// Ok when disabled. When enabled, checks what Fast DDS would refuse, every problem at once,
  /// each naming the field and the file:
  ///  - every file exists and is readable;
  ///  - the certificates and the key parse (PEM);
  ///  - the certificate is signed by the identity CA (not by another CA);
  ///  - the certificate and both CA certificates are valid now (not expired, not yet valid);
  ///  - the private key is the certificate's;
  ///  - the governance and permissions documents verify against the permissions CA;
  ///  - the permissions' subject_name equals the certificate's subject in RFC 2253 form, and
  ///    that grant is valid now (its dates read as local time, as Fast DDS 2.9 reads them).
  Status Validate() const;
};

/// The subject of the CA certificate (PEM) at `path` in OpenSSL's one-line form
/// ("/O=HumanPT/CN=HumanPT CA 48fa26e3"): what Fast DDS announces as a participant's
/// permissions CA (the "dds.perm_ca.sn" property of its permissions token) and compares before
/// it accepts a remote participant's permissions. Errors (kInvalidConfig): the file cannot be
/// read or is not a PEM certificate, naming the path.
Expected<std::string> CaSubjectOneLine(const std::string& path);

/// The Fast DDS participant properties of secured `files` (name, value): the three builtin
/// plugins and each file as a "file://" URI of its absolute path.
std::vector<std::pair<std::string, std::string>> SecurityProperties(const SecurityFiles& files);

}  // namespace hpt::framework
