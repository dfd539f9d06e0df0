"""The pipeline stages of htm and the science they use (domains, networks, planning)."""
