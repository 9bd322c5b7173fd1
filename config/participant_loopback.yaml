# One-host runs over UDP bound to 127.0.0.1 with unicast discovery (no multicast).
domain_id: 0
name: hpt
transport: loopback
