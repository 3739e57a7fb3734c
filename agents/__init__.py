"""DDPG agents for fuzzynav: config -> networks, buffer, noise -> ddpg -> train loop -> run directory
(checkpoint, rundir, plots) -> evaluate (metrics). `fuzzynav` (agents.cli) is the command line.
The simulator is reached only through gymnasium (agents.envs)."""
