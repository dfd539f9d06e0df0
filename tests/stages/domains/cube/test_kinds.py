import numpy as np

from stages.domains import kinds_of_frame
from stages.domains.cube.spec import CUBE_QPOS, NQ, NV, cube_resting


def test_a_cube_on_the_table_rests_and_one_a_centimetre_higher_is_lifted() -> None:
    states = np.zeros((3, NQ + NV))
    states[:, CUBE_QPOS + 2] = [0.02, 0.029, 0.05]
    assert cube_resting(states).tolist() == [1, 1, 0]
    assert kinds_of_frame("cube", "--kind-head") is cube_resting
