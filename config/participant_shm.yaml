# One-host runs: shared memory only (sends nothing on any network interface).
domain_id: 0
name: hpt
transport: shm
shm_segment_mib: 32
