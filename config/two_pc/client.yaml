# The client PC (vision: hpt_world, hpt_client) at 10.77.0.1, the server PC (robot) at 10.77.0.2,
# with DDS Security (the default of the two-PC deployment; client_plain.yaml is the plain file).
# Unicast discovery: to this PC's own address (its processes find each other) and to the other
# PC's. Between the PCs the data goes over UDP, encrypted; inside a PC over shared memory.
#
# The keystore lives at /etc/hpt/keystore on both PCs (made on the client PC, which keeps the CA's
# key; tools/hpt_keys):
#   tools/hpt_keys create-keystore /etc/hpt/keystore
#   tools/hpt_keys create-enclave /etc/hpt/keystore hpt_client client
#   tools/hpt_keys create-enclave /etc/hpt/keystore hpt_server server
# then copy ca.cert.pem, governance.xml, governance.p7s and enclaves/hpt_server/ to the server PC's
# /etc/hpt/keystore (never ca.key.pem). `tools/hpt_keys check /etc/hpt/keystore hpt_client` says
# whether Fast DDS will accept the files; a missing file is refused before Fast DDS starts,
# naming this file, the field and the path.
domain_id: 0
name: hpt_client
transport: lan
lan:
  interfaces: [10.77.0.1]
  peers: [10.77.0.1, 10.77.0.2]
security:
  enabled: true
  keystore: /etc/hpt/keystore
  enclave: hpt_client
