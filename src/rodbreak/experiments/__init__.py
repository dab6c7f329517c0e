"""The experiments: the protocol registry (registry) and the protocols (twist and quench in
protocols, release, impact), and mesh-convergence studies (convergence)."""
