"""docker/compose.yaml and the default launch set describe the same processes (no Docker needed)."""
from __future__ import annotations

import yaml

from rosco.launch.config import ProcessSpec, load_launch_set
from tests.support import REPO

DOCKER = REPO / "docker"
LAN_URL = "udpm://239.255.76.67:7667?ttl=1"


def restart_policy(spec: ProcessSpec) -> str:
    """The Docker restart policy closest to a process's respawn settings."""
    if not spec.respawn:
        return "no"
    return "unless-stopped" if spec.max_respawns < 0 else f"on-failure:{spec.max_respawns}"


def test_compose_services_mirror_the_default_launch_set() -> None:
    compose = yaml.safe_load((DOCKER / "compose.yaml").read_text())
    launch_set = load_launch_set("default")
    services = compose["services"]
    assert sorted(services) == sorted(p.name for p in launch_set.processes)
    for spec in launch_set.processes:
        service = services[spec.name]
        assert service["command"] == spec.argv(python="python"), spec.name
        assert service["restart"] == restart_policy(spec), spec.name
        assert service["network_mode"] == "host"
        assert service["environment"]["LCM_DEFAULT_URL"] == LAN_URL
        assert service["build"] == {"context": "..", "dockerfile": "docker/Dockerfile"}


def test_dockerfile_installs_the_repo_and_launches_the_default_set() -> None:
    lines = [line.strip() for line in (DOCKER / "Dockerfile").read_text().splitlines()
             if line.strip() and not line.startswith("#")]
    assert lines[0] == "FROM python:3.11-slim"
    assert "COPY . ." in lines and "RUN pip install ." in lines
    assert lines[-1] == 'CMD ["rosco", "launch", "default"]'
