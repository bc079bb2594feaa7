"""The test suite, one folder per layer (``sim/``, ``controllers/``, ``render/``,
``envs/``) and per domain (``domains/<domain>/``), the cross-cutting checks at the top
(``test_behaviour_hashes.py``, ``test_reference_replay.py``, packaging, tools).

The conformance checks of every domain and backend (``envs/test_api_conformance.py``)
run from the domains' descriptors, so a new domain is covered once its package is
listed in ``macmujoco.domains.DOMAINS``. This file's folder is on ``sys.path`` (pytest
puts a conftest's folder there), so every test imports the helpers beside it
(``bitwise``, ``behaviour_hashes``, ``reference_replay``) by name.
"""
