"""What the abstract backends (the paper's reference dynamics, ``backend="abstract"``)
share: :mod:`~macmujoco.abstract.canvas`, the numpy drawing of their ``rgb_array``
renders, and :mod:`~macmujoco.abstract.uniforms`, buffered random numbers.

The backends themselves live with their domains:
:mod:`macmujoco.domains.box_pushing.abstract`,
:mod:`macmujoco.domains.capture_target.abstract` and
:mod:`macmujoco.domains.warehouse.abstract`; create them with
``macmujoco.make(ENV_ID, backend="abstract", ...)``.
"""
