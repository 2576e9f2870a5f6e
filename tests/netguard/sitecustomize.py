"""Loaded by every Python process the test suite starts (this folder is on their PYTHONPATH):
the network guard of lfs_test_netguard.py."""

import lfs_test_netguard

lfs_test_netguard.install()
