"""One module per stage of the registry (`stages.orchestration.registry`)."""
