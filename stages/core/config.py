"""Typed configuration of every stage: one frozen dataclass per stage, its defaults the paper's.

The presets (`stages.settings.presets`) replace some of these values, per preset and per domain. Each field's
docstring is the help text of its command-line option (`stages.core.field_help`)."""

from __future__ import annotations

from dataclasses import dataclass

from stages.core.params import keyless


@dataclass(frozen=True)
class CollectConfig:
    n_contexts: int = 150
    """Environments (contexts) to collect, each with its own obstacle layout."""
    n_trajectories: int = 50
    """Random-action trajectories per context."""
    trajectory_length: int = 20
    """Actions per trajectory (each trajectory holds one more image than actions)."""


@dataclass(frozen=True)
class NetworkConfig:
    """What every trained network's config holds: the images it sees, its widths, its schedule and its
    arithmetic (a config may change the defaults)."""

    image_size: int = 64
    """Side in pixels of the images the networks see (the data is resized to it)."""
    channels: tuple[int, ...] = (32, 64, 128, 256)
    """Convolution widths, one stride-2 layer each (on the command line: 32,64,128)."""
    epochs: int = 20
    """Training epochs; a checkpoint is saved after each, so training resumes from the last one."""
    batches_per_epoch: int = 300
    """Updates per epoch."""
    lr: float = 1e-3
    """Adam learning rate."""
    precision: str = keyless("auto", at="fp32")
    """Arithmetic of the networks: auto (bfloat16 autocast on CUDA and on CPUs with AMX or AVX-512 BF16,
    else float32), fp32 or bf16."""


@dataclass(frozen=True)
class CvaeConfig(NetworkConfig):
    latent_dim: int = 4
    """Size of the latent code z of p(o | c)."""
    batches_per_epoch: int = 500
    batch_size: int = 32
    """Images per update."""
    sigma: float = 0.1
    """Standard deviation of the Gaussian image likelihood."""
    kl_warmup: float = 0.3
    """Fraction of training over which the KL weight ramps from 0 to 1."""
    free_bits: float = 0.5
    """Nats per latent dimension (batch mean) the KL term leaves unpenalised during the warm-up."""
    foreground_weight: float = keyless(1.0)
    """Weight in the reconstruction loss of the pixels where an image differs from its context image (the
    agent), against 1 for the rest: above 1 keeps a decoder from learning the bare scene when the agent
    is a few pixels."""
    decoder_width: int = keyless(0)
    """Channels of the `paint` decoder's full-resolution layers (0: the first of `channels`): most of a
    decoded image's arithmetic is there, and it falls with the square of this width."""
    mix_kernel: int = keyless(3)
    """Side (odd) of the `paint` decoder's convolution over its features and the context image at full
    resolution; 1 mixes each pixel alone, with a ninth of the arithmetic."""
    decoder: str = keyless("paint")
    """`paint`: a convolutional decoder paints the agent over the context image; `object`: the context's own
    agent (what differs from the scene's median background) is moved and turned to the pose in z, for a
    domain whose scene stays while the agent's shape changes between contexts."""
    condition: str = keyless("context")
    """`context`: p(o | c) of the environment's context image; `first-frame`: p(o | o_0), conditioned on the
    first frame of the frame's trajectory, for a domain with one environment where the start image shows
    what the context image cannot (where a free object lies): plans then hallucinate from the start image."""


CONDITIONS = ("context", "first-frame")
"""What a CVAE may be conditioned on (CvaeConfig.condition)."""


@dataclass(frozen=True)
class EncoderConfig(NetworkConfig):
    """The image encoder of the energy model and of the inverse model."""

    encoder: str = keyless("conv")
    """`conv`: stride-2 convolutions and a linear layer; `keypoints`: 3 x 3 convolutions that keep half the
    image's side, a spatial softmax over `keypoints` learned maps and a head on their expected positions, for
    a small object's position; `both`: the two side by side, one linear layer over the convolutional map
    and the keypoints' features."""
    keypoints: int = keyless(32)
    """Feature maps of the `keypoints` (and `both`) encoder, each giving one (x, y)."""
    keypoint_channels: tuple[int, ...] = keyless((16, 32, 32))
    """Widths of the keypoint encoder's 3 x 3 convolutions (only the second has stride 2); about the
    arithmetic of the stride-2 trunk of (32, 64, 128) at 32 pixels."""


@dataclass(frozen=True)
class CpcConfig(EncoderConfig):
    z_dim: int = 32
    """Size of the embedding z in the bilinear score log f(o, o') = z'^T W z."""
    contexts_per_batch: int = 8
    """Contexts per update; the anchors of one context serve as each other's negatives."""
    anchors_per_context: int = 16
    """Anchor frames per context and update."""
    min_k: int = 1
    """Smallest step ahead of a positive (0 pairs a frame with itself and teaches no reachability)."""
    max_k: int = 2
    """Positives are the frame k steps ahead in the same trajectory, k drawn from min_k..max_k."""
    k_decay: float = keyless(1.0)
    """How a positive's k is drawn: 1, uniformly from min_k..max_k; below 1, with weight k_decay ** (k -
    min_k), so that the energy model links a frame most strongly to its next few steps while positives up
    to max_k still teach what lies between (a temporal distance, as a discounted future)."""
    negatives: int = 16
    """Extra negatives per context drawn from other frames of that context."""
    altered_negatives: int = keyless(0)
    """Extra negatives per anchor: its positive as the domain alters it (insertion: the shape turned in
    place by a quarter or half turn; arm: the block moved), which only a model that sees the alteration
    tells apart (0: none)."""
    positives_within_stratum: bool = keyless(False)
    """Never draw a positive past the first frame of another kind than its anchor's (arm: a free block's
    positives end at its grasp), so that an edge from a frame of one kind ends where the kind changes, as
    the domain's check judges a plan's edges."""
    balanced_anchors: bool = keyless(False)
    """Draw anchors equally from each kind of frame the domain tells apart (arm: block held, block lying
    free) instead of uniformly over frames, so that a rare kind is trained on as often as a common one."""
    hallucinated_negatives: int = 16
    """Extra negatives per context drawn from CVAE samples for that context (0 turns them off)."""
    samples_per_context: int = 64
    """CVAE samples drawn once per training context to serve as negatives."""
    init_from_cvae: bool = True
    """Start the encoder from the trained CVAE's posterior encoder instead of random weights."""
    plausibility_weight: float = 1.0
    """Weight of the plausibility loss: a head on z learns to tell CVAE reconstructions of real frames
    from CVAE prior samples, so malformed hallucinations can be left out of the graph (0 turns it off)."""
    plausibility_samples: int = 8
    """Reconstructions and as many prior samples per context and update for the plausibility loss."""
    plausibility_quantile: float = 0.05
    """A node is implausible when it scores below this quantile of held-out reconstructions of real frames."""


@dataclass(frozen=True)
class InverseConfig(EncoderConfig):
    epochs: int = 10
    batch_size: int = 64
    """Transitions per update."""
    lr: float = 3e-4
    """Adam learning rate (a faster rate leaves the network stuck at predicting no motion)."""
    max_k: int = 8
    """Targets lie 1..max_k steps ahead; the label is the summed displacement, clipped to the action range."""
    action_bins: int = keyless(0)
    """0: regress the action (squared error). n > 1: classify each action component into n evenly spaced
    values (cross-entropy) and act on the most likely, which picks one way where two are equally good, such
    as a half turn either way."""
    history: int = keyless(0)
    """1: the model also sees the observation one step before the current one, from which the agent's
    motion shows (for an agent that keeps its momentum); 0: the current observation only."""
    kind_head: bool = keyless(False)
    """Also train a classifier of each image's kind of frame (the domain's, from the dataset's states; arm:
    block held or free), from which the controller never heads past a plan's change of kind (a grasp)
    before the observation shows it."""


@dataclass(frozen=True)
class ClassifierConfig(NetworkConfig):
    z_dim: int = 32
    """Size of the embedding z; the logit that two images are close is z'^T W z, as CPC's log f."""
    batch_size: int = 128
    """Image pairs per update, half positive and half negative."""
    within: int = 2
    """Positives are pairs of frames 1..within steps apart in the same trajectory (SPTM's h)."""
    init_from_cvae: bool = True
    """Start the encoder from the trained CVAE's posterior encoder, as the energy model does, instead of
    random weights (where the store has a CVAE of the same image size and widths)."""


@dataclass(frozen=True)
class VideoConfig(NetworkConfig):
    image_size: int = 64
    """Side in pixels of the frames the predictor sees and predicts (the data is resized to it)."""
    channels: tuple[int, ...] = (32, 64, 128, 256)
    """Convolution widths of the encoder and decoder, one stride-2 layer each."""
    latent_dim: int = 16
    """Size of the latent state that each action moves."""
    batch_size: int = 32
    """Sequences per update."""
    rollout: int = 10
    """Frames predicted from one observed frame during training, without seeing the true ones."""


@dataclass(frozen=True)
class MemoryConfig:
    memory_budget: float = 0.0
    """GiB that the dataset's frames may take in memory at the networks' resolution (0: no limit). A dataset
    that fits trains exactly as without a budget; a larger one trains on a window of as many contexts as fit,
    read from its file and moved on every --rotate-every updates."""
    rotate_every: int = 200
    """Updates between two moves of the window of contexts in memory, each replacing a quarter of it (only
    when the dataset's frames exceed the memory budget)."""


NO_BUDGET = MemoryConfig()


@dataclass(frozen=True)
class ForesightConfig:
    horizon: int = 15
    """Actions per sequence that the cross-entropy method searches over."""
    iterations: int = 3
    """Cross-entropy method iterations per plan."""
    samples: int = 200
    """Action sequences drawn per iteration."""
    elites: int = 10
    """Best sequences the next iteration's Gaussian is fitted to."""
    act_steps: int = 10
    """Actions of the best sequence executed before planning again."""


REENCODINGS = ("pixels", "latents")
"""How oversampling judges a hallucination (`HallucinateConfig.reencode`)."""


@dataclass(frozen=True)
class HallucinateConfig:
    n_samples: int = 300
    """Images hallucinated from the CVAE for the new context, or frames drawn from the dataset for a domain
    with one environment (the nodes of the graph)."""
    oversample: float = 1.5
    """Draw this many times n_samples and keep those the CVAE re-encodes best (1 keeps every sample)."""
    reencode: str = keyless("pixels")
    """How oversampling judges a sample: `pixels` (decode the mean of q(z | o, c) again and compare the
    images) or `latents` (compare that mean with the latent the sample came from; no second decoding)."""
    precision: str = keyless("auto", at="fp32")
    """Arithmetic of the networks: auto (bfloat16 autocast on CUDA and on CPUs with AMX or AVX-512 BF16,
    else float32), fp32 or bf16."""


@dataclass(frozen=True)
class GraphConfig:
    weight: str = "density"
    """Edge weight: `density` (normalised density ratio sum_s f(s, j) / f(i, j)), `energy` (1 / f) or
    `binary` (1 for every edge the pruning threshold keeps)."""
    reject_implausible: bool = True
    """Leave out the hallucinations the connectivity model scores as implausible (below its floor)."""
    memory: bool = keyless(False)
    """For a domain planned over dataset frames: plan over a memory graph of every frame, the data's own
    steps as edges with a few shortcuts per frame (sparse), instead of a random draw of n_samples frames."""
    memory_k: int = keyless(8)
    """Shortcut edges per frame of a memory graph: to the frames the energy model links it to most
    strongly."""
    memory_shortcuts: str = keyless("both-ways")
    """How a memory graph's shortcuts (and the start's and goal's joins) are chosen: `both-ways` (linked in
    both directions, so a step that cannot be undone comes from the data's own steps) or `forward`."""
    memory_candidates: int = keyless(0)
    """Frames each frame's shortcuts are chosen among (drawn once at random; 0: every frame)."""
    memory_within_kind: bool = keyless(False)
    """Drop a memory graph's shortcuts between frames of different kinds as the dataset's states tell them
    (arm: block lying free, block held), so that a change of kind, such as a grasp, enters a plan only on
    the data's own steps."""
    join_k: int = keyless(32)
    """Frames the start joins (and that join the goal) by their strongest links, in a memory graph."""


@dataclass(frozen=True)
class PlanConfig:
    prune: bool = True
    """Drop edges whose normalised score is below the tightest threshold that still joins start and goal."""
    prune_slack: float = 0.5
    """The pruning threshold is this fraction of the tightest connecting threshold (1 = tightest)."""
    edge_power: float = keyless(1.0)
    """The search adds up edge weights raised to this power: above 1, a long weak edge costs more than the
    two shorter edges through a node between its ends, so that a plan passes more waypoints, each one
    step in one direction."""


MEMORY_SHORTCUTS = ("both-ways", "forward")
"""How a memory graph's shortcuts are chosen (see GraphConfig.memory_shortcuts)."""

TURN_TARGETS = ("off", "goal", "waypoint", "stalled")
"""What the controller's `turn_to` turns the agent onto."""


@dataclass(frozen=True)
class ExecuteConfig:
    max_steps: int = 0
    """Steps before giving up (0: the task's value, else the domain's default)."""
    replan_every: int = 0
    """Replan every r steps (0: the task's value, else the domain's default)."""
    threshold: float = 0.0
    """Success distance to the goal (0: the task's value, else the domain's default)."""
    reach_margin: float = 0.0
    """Log-probability above the plan's edge threshold at which a waypoint counts as reached."""
    lookahead: int = 0
    """Waypoints past the current one that the controller may skip to when they look reachable."""
    stall_steps: int = 30
    """Replan at once when the waypoint has not advanced for this many steps."""
    freeze_steps: int = keyless(0)
    """Also a stall: the observation has not changed for this many steps (an agent pressed into a wall
    that each replan sends the same way; 0: not watched)."""
    avoid_stalled: bool = True
    """Leave a waypoint the controller stalled on out of every later plan of the episode."""
    avoid_alike: bool = True
    """With avoid_stalled, also leave out every node the energy model links both ways to the stalled
    waypoint at the plan's edge threshold (its look-alikes), so that one stall clears that place."""
    densify_after: int = 2
    """At this many stalls in one episode the graph is too sparse where the block is: hallucinate
    densify_factor times as many nodes and plan over the denser graph from then on (once per episode; 0
    never)."""
    densify_factor: float = 2.0
    """How many times the preset's number of nodes the denser graph has."""
    refine_nodes: int = keyless(0)
    """At each stall, hallucinate this many nodes between the observation and the waypoint stalled on
    (from the CVAE's latents between theirs), add those the plausibility head passes to the graph and
    replan (0: never)."""
    refine_spread: float = keyless(0.5)
    """How far the refining nodes stray from the line between the two latents, in the prior's standard
    deviations."""
    refine_draws: int = keyless(0)
    """0: the refining nodes lie between the two latents. n > 0: draw n images from the CVAE's prior
    instead and keep the refine_nodes that the energy model links most strongly from the observation or
    to the waypoint."""
    hold_way: bool = keyless(False)
    """With an inverse model that classifies each action component into bins (train-inverse
    --action-bins): at each new waypoint, draw one bin per component from the model's probabilities and,
    until the waypoint changes, act on the likeliest value on that bin's side of zero, so that two ways
    about as good are not swapped from step to step."""
    task_nodes: int = keyless(0)
    """Before the first plan, add this many nodes that the energy model links most strongly from the start
    (half) or to the goal (half): for a domain planned over dataset frames, out of every frame of the
    dataset; else hallucinated as at a stall (refine_draws). 0: none."""
    turn_to: str = keyless("off")
    """Where the domain reads turns from images (insertion): `goal`: once the agent lies at the goal's
    position (within its own radius, for a long agent), whichever waypoint the plan heads for, turn it
    onto the goal's orientation the shorter way, one way kept near a half turn, in place of the inverse
    model's torques; `waypoint`: the same at every waypoint; `stalled`: at the goal, and at
    every waypoint once the episode has stalled; `off`."""


@dataclass(frozen=True)
class EvaluateConfig:
    n_tasks: int = 20
    """Held-out test tasks to run (the first n of the domain's test split)."""


def encoder_channels(config: CpcConfig | InverseConfig) -> tuple[int, ...]:
    """The widths of the convolutions of the encoder the config chooses."""
    return config.keypoint_channels if config.encoder == "keypoints" else config.channels
