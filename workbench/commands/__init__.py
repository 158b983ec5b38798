"""The ``workbench`` commands, one module per command group; :mod:`workbench.cli` builds the parser from them.

Each module holds its ``cmd_*`` functions and an ``add_*_parsers(sub)`` that declares their
arguments (``predicting`` for ``predict`` / ``stream``, whose handlers live in :mod:`workbench.deploy.commands`). The commands
import what they use inside their functions on purpose (start-up time: ``workbench --help`` or
``list`` must not import scikit-learn, Optuna or aeon); no such import hides a cycle
(``tests/architecture/test_imports.py`` counts them as edges).
"""
