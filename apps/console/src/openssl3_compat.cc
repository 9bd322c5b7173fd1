// hpt_openssl3_compat: lets Debian 12's civetweb 1.15 serve TLS with OpenSSL 3.
//
// civetweb 1.15 loads OpenSSL at run time (dlopen "libssl.so") and looks up each function it
// uses by name. One of them, SSL_get_peer_certificate, is no longer exported by OpenSSL 3, where
// it became a macro for SSL_get1_peer_certificate (the same function: it returns the peer's
// certificate with one more reference, or null). civetweb calls the null pointer it got after
// every TLS handshake, so every connection dies right after it.
//
// This module carries the SONAME "libssl.so" and depends on the real libssl.so.3. hpt_console
// loads it (by its path, ServerOptions::openssl_compat_module) before civetweb initializes TLS;
// glibc's dlopen then answers civetweb's dlopen("libssl.so") with this already loaded object,
// and each lookup through its handle finds this one function here and every other one in the
// libssl.so.3 it depends on.
#include <openssl/ssl.h>

#undef SSL_get_peer_certificate
extern "C" {
X509* SSL_get_peer_certificate(const SSL* ssl);
__attribute__((visibility("default"))) X509* SSL_get_peer_certificate(const SSL* ssl) {
  return SSL_get1_peer_certificate(ssl);
}
}
