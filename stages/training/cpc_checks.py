"""Checks of `train-cpc` options against the dataset and domain, made before any work starts."""

from __future__ import annotations

import h5py

from artifacts.errors import HtmError
from artifacts.store import ArtifactInfo
from stages.core.config import CpcConfig
from stages.domains import domain_spec, kinds_of_frame
from stages.domains.base import Strata
from stages.training.cpc_losses import Alter


def check_without_cvae(config: CpcConfig) -> None:
    """Without a CVAE there is nothing to hallucinate negatives or train the plausibility head from."""
    if config.hallucinated_negatives or config.plausibility_weight > 0:
        raise HtmError(
            "without a CVAE the connectivity model takes neither hallucinated negatives nor a plausibility "
            "head; pass --hallucinated-negatives 0 --plausibility-weight 0, or give a --cvae"
        )


def domain_alteration(domain: str, config: CpcConfig) -> Alter | None:
    """The domain's alteration when the config asks for altered negatives (None when it does not)."""
    if not config.altered_negatives:
        return None
    alter = domain_spec(domain).altered
    if alter is None:
        raise HtmError(f"the {domain} domain has no altered frames; leave --altered-negatives at 0")
    return alter


def domain_strata(dataset: ArtifactInfo, config: CpcConfig) -> Strata | None:
    """The domain's strata of frames when the config asks for balanced anchors (None when it does not)."""
    return kinds_of_frame(dataset.domain, "--balanced-anchors") if config.balanced_anchors else None


def horizon_strata(dataset: ArtifactInfo, config: CpcConfig) -> Strata | None:
    """The domain's strata of frames when the config keeps positives within the anchor's stratum (None
    when it does not)."""
    if not config.positives_within_stratum:
        return None
    return kinds_of_frame(dataset.domain, "--positives-within-stratum")


def check_steps_ahead(dataset: ArtifactInfo, config: CpcConfig) -> None:
    with h5py.File(dataset.path, "r") as f:
        length = f["observations"].shape[2] - 1
    if config.min_k > length:
        raise HtmError(
            f"--min-k ({config.min_k}) exceeds the {length} steps of the dataset's trajectories; "
            "choose a smaller one"
        )
