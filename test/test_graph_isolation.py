"""Two runs on one machine never see each other (issue 12, item 1): each ``fly`` on the node
graph claims a ROS domain of its own, unless the user gives one on purpose."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from crazyflie_sil.domains import DOMAIN_POOL, check_domain, claim_domain
from crazyflie_sil.paths import dds_profile_path


def _counts(bag: Path) -> dict[str, int]:
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: t["message_count"]
            for t in info["topics_with_message_count"]}


def test_claimed_domains_are_distinct_and_released() -> None:
    with claim_domain() as a, claim_domain() as b:
        assert a != b and a in DOMAIN_POOL and b in DOMAIN_POOL
        with claim_domain(start=a - DOMAIN_POOL.start) as c:  # a is held: the next one
            assert c not in (a, b)
    with claim_domain(start=a - DOMAIN_POOL.start) as again:
        assert again == a  # released at the end of the block


@pytest.mark.parametrize("bad", [-1, 233, True, "7", 1.5])
def test_domain_ids_out_of_range_refused(bad: object) -> None:
    with pytest.raises(ValueError, match="--domain"):
        check_domain(bad)  # type: ignore[arg-type]


@pytest.mark.slow
def test_two_five_process_flights_two_seconds_apart_fly_their_own(tmp_path: Path) -> None:
    """Both report plan A's 17.32 s, and each bag holds exactly its own messages: one
    /cf1/motors and one ground-truth message per tick of its own flight."""
    env = dict(os.environ, FASTDDS_DEFAULT_PROFILES_FILE=str(dds_profile_path()))
    env.pop("ROS_DOMAIN_ID", None)  # both would inherit one domain: the case to avoid

    def fly(name: str) -> subprocess.Popen:
        return subprocess.Popen(
            [sys.executable, "-m", "crazyflie_sil.cli", "fly", "--plan", "A", "--no-report",
             "--out", str(tmp_path / name)],
            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    first = fly("o1")
    time.sleep(2.0)  # the scenario of the issue, not a synchronisation
    second = fly("o2")
    outs = [p.communicate(timeout=300)[0] for p in (first, second)]
    domains = []
    for name, p, out in zip(("o1", "o2"), (first, second), outs, strict=True):
        assert p.returncode == 0, out
        summary = json.loads((tmp_path / name / "summary.json").read_text())
        assert summary["status"] == "complete" and summary["flight_time"] == 17.32, out
        counts = _counts(tmp_path / name / "bag")
        assert counts["/cf1/motors"] == summary["ticks"], counts
        assert counts["/cf1/ground_truth/odom"] == summary["ticks"], counts
        domains += [line for line in out.splitlines() if "ROS domain" in line]
    assert len(domains) == 2 and domains[0] != domains[1], domains
