# The server PC (robot: hpt_puma_sim or the real controller's line, hpt_alter_adapter) at
# 10.77.0.2, the client PC (vision) at 10.77.0.1, with DDS Security (the default of the two-PC
# deployment; server_plain.yaml is the plain file). Unicast discovery: to this PC's own address
# and to the other PC's. Between the PCs the data goes over UDP, encrypted; inside a PC over
# shared memory. The adapter logs every participant it refuses ("alter_adapter: security:
# refused participant ...": no certificate, another CA, permissions that do not verify).
#
# The keystore lives at /etc/hpt/keystore: ca.cert.pem, governance.xml, governance.p7s and
# enclaves/hpt_server/ copied from the client PC, which made them (see client.yaml).
domain_id: 0
name: hpt_server
transport: lan
lan:
  interfaces: [10.77.0.2]
  peers: [10.77.0.2, 10.77.0.1]
security:
  enabled: true
  keystore: /etc/hpt/keystore
  enclave: hpt_server
