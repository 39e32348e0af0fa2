"""services/perception: the head cameras' tags, faces, RGB-D snapshots and clicked points, and
the task frames of deployments (homes.deployments) next to tags (`python -m services.perception`).

Named frames it makes: `tag_<id>` (a tag's last known pose), `task_<deployment>` (a deployed
behavior's task frame, hanging from its tag) and the face frames that detect_face creates.
"""
