"""One small plug-in per seam, each named ``examples.plugins.<module>:<Name>`` on the command line.

Run from the repository root (the ``procompnav`` command finds modules in the working directory);
``tests/test_plugins.py`` runs every one through ``procompnav eval``.
"""
