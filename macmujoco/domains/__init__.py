"""One package per domain, each whole: its specification, both backends, its MuJoCo
scene and macro-actions, its scripted policies and its benchmark cases; each exposes
its descriptor (:class:`~macmujoco.envs.spec.DomainSpec`) as ``DOMAIN``.

Adding a domain is adding its package and one line below.
"""

from macmujoco.domains import box_pushing, capture_target, warehouse
from macmujoco.envs.spec import DomainSpec

#: env id -> descriptor of every domain
DOMAINS: dict[str, DomainSpec] = {d.env_id: d for d in (
    box_pushing.DOMAIN,
    capture_target.DOMAIN,
    warehouse.DOMAIN,
)}

__all__ = ["DOMAINS"]
