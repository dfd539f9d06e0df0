"""What each stage is given and keyed by: the presets per domain, and the specs of the artifacts that
`htm run` chains. Above `core` and `domains`, which they read."""
