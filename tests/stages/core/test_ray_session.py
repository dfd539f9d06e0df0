"""A cluster that is not there: one line naming its address, not Ray's minutes of retries."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest

from artifacts.errors import HtmError
from stages.core.ray_session import check_reachable, head_of
from tests.helpers import assert_one_line_error, htm


def test_the_head_of_an_address() -> None:
    assert head_of("10.0.0.5:6379") == ("10.0.0.5", 6379)
    assert head_of("ray://head.example:10001") == ("head.example", 10001)
    assert head_of("auto") is None and head_of("local") is None


def closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_closed_port_is_refused_and_an_open_one_passes() -> None:
    port = closed_port()
    with pytest.raises(HtmError, match=f"no Ray cluster answers at 127.0.0.1:{port}") as caught:
        check_reachable(f"127.0.0.1:{port}")
    assert "ray start --head" in str(caught.value)
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()
        check_reachable(f"127.0.0.1:{server.getsockname()[1]}")


@pytest.mark.parametrize("via_environment", [False, True])
def test_collect_on_a_cluster_that_is_not_there_is_one_line(tmp_path: Path, via_environment: bool) -> None:
    address = f"127.0.0.1:{closed_port()}"
    args = ["collect", "--domain", "wall", "--preset", "tiny", "--executor", "ray"]
    if via_environment:
        result = htm(*args, store=tmp_path / "s", env={"RAY_ADDRESS": address})
    else:
        result = htm(*args, "--address", address, store=tmp_path / "s")
    assert_one_line_error(result, f"no Ray cluster answers at {address}")
    assert "gcs_client" not in result.stderr
