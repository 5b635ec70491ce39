"""Search engines other than probplan's own pure-Python search (probplan.search).

``fd``: Fast Downward's C++ search run on probplan's grounding, through the SAS+ file of
probplan.sas (docs/engines.md).
"""
