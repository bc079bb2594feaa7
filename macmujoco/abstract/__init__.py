"""The paper's reference dynamics behind the shared API (``backend="abstract"``).

* :mod:`~macmujoco.domains.box_pushing.abstract`: Box Pushing grid (macro and primitive).
* :mod:`~macmujoco.domains.capture_target.abstract`: Capture Target torus (flicker, slip noise).
* :mod:`~macmujoco.domains.warehouse.abstract`: Warehouse Tool Delivery kinematic room.
* :mod:`~macmujoco.abstract.canvas`: the numpy drawing used by their ``rgb_array``
  renders; :mod:`~macmujoco.abstract.uniforms`: buffered random numbers.

Create them with ``macmujoco.make(ENV_ID, backend="abstract", ...)``. Each module's
docstring specifies its dynamics, tick order, observation encodings and global state.
"""
