import dataclasses

import numpy as np
import torch

from stages.control.episode import Limits
from stages.data.tasks import held_out_task
from stages.domains import make_domain
from stages.methods.inverse import drive_to_goal
from stages.nets.inverse import InverseModel


def test_the_inverse_model_is_driven_at_the_goal_until_the_step_limit() -> None:
    torch.manual_seed(0)
    domain = make_domain("wall")
    model = InverseModel(32, (8, 16, 32), domain.spec.action_dim, domain.spec.action_bound).eval()
    task = held_out_task(domain, "test", 0)
    episode = drive_to_goal(domain, task, model, Limits(7, 7, 0.01, None, 30))
    assert episode.steps == 7 and len(episode.observations) == 8 and len(episode.states) == 8
    assert len(episode.plans) == 1 and episode.plans[0].images.shape == (2, 32, 32, 3)
    assert episode.scores == [] and episode.plan_seconds == []
    assert episode.final_distance == domain.distance(episode.states[-1], task.goal)
    assert np.abs(np.stack(episode.actions)).max() <= domain.spec.action_bound

    at_goal = dataclasses.replace(task, start=task.goal)
    reached = drive_to_goal(domain, at_goal, model, Limits(7, 7, 0.01, None, 30))
    assert reached.success and reached.steps == 0
    domain.close()
