"""Out-of-distribution scores of held-out test contexts against odd context images, for one store's CVAE.

The held-out contexts are drawn like the training contexts, so they should score about 1 or less; the odd
images (noise, a blank table, colours inverted, a grey version) should score above the warning threshold.

    python tools/context_ood.py --store S [--tasks 20]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np
import torch

from artifacts.store import Store
from stages.data.tasks import held_out_task, render_task
from stages.domains import make_domain
from stages.nets.load import load_cvae
from stages.planning.context_ood import WARN_ABOVE, score_context, training_contexts

CPU = torch.device("cpu")


def odd_images(context: np.ndarray) -> dict[str, np.ndarray]:
    grey = cv2.cvtColor(cv2.cvtColor(context, cv2.COLOR_RGB2GRAY), cv2.COLOR_GRAY2RGB)
    table = np.full_like(context, int(np.median(context)))
    noise = np.random.default_rng(0).integers(0, 256, context.shape, np.uint8)
    return {"grey": grey, "blank table": table, "inverted": 255 - context, "noise": noise}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--store", type=Path, required=True)
    parser.add_argument("--tasks", type=int, default=20)
    args = parser.parse_args(argv)
    store = Store(args.store)
    cvae_info = store.resolve(None, "cvae")
    cvae = load_cvae(cvae_info, CPU)
    training = training_contexts(store, cvae_info)
    if training is None:
        raise SystemExit("the CVAE's dataset is not in the store")
    domain = make_domain("wall")
    contexts = [render_task(domain, held_out_task(domain, "test", i))[0] for i in range(args.tasks)]
    domain.close()
    held_out = np.array([score_context(cvae, c, training, CPU).score for c in contexts])
    print(f"{cvae_info.id}: {len(training)} training contexts; warning above {WARN_ABOVE:g}")
    print(
        f"  {args.tasks} held-out test contexts: min {held_out.min():.2f}, median {np.median(held_out):.2f}, "
        f"max {held_out.max():.2f}; above the threshold: {int((held_out > WARN_ABOVE).sum())}"
    )
    for name, image in odd_images(contexts[0]).items():
        print(f"  {name} (from test context 0): {score_context(cvae, image, training, CPU).score:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
