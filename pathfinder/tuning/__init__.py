"""``pathfinder tune``'s parts that are not the command line: the search space and the storage.

Optuna does the searching, pruning and bookkeeping; nothing here is a search of its own.
"""
