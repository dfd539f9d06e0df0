"""Above the stages: `htm run` and `htm sweep`, which chain the stages of the registry."""
