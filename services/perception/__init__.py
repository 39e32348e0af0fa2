"""services/perception: the head cameras' tags, faces, RGB-D snapshots and clicked points, and
the deployments that bind behaviors to task frames next to tags (`python -m services.perception`).

Named frames it makes: `tag_<id>` (a tag's last known pose), `task_<deployment>` (a deployed
behavior's task frame, hanging from its tag) and the face frames that detect_face creates.
"""


def tag_frame(tag_id: int) -> str:
    return f"tag_{tag_id}"


def task_frame_name(deployment: str) -> str:
    return f"task_{deployment}"
