# apps/lockstep: declared here.
