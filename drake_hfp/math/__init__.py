"""The tool-space maths: OAT angles, Φ, Γ, Λ, Λ̇, relocation (numpy and numba only)."""
