"""The PDDL front end: text to checked syntax tree, and back.

``syntax`` (the tree), ``parser`` (text -> tree, syntax errors, unsupported features),
``check`` (undefined names, arity, types), ``formatter`` (tree -> text), ``plan`` (plan
files).  Nothing is imported here, so that ``import probplan.pddl.syntax`` does not pay
for lark; see docs/pddl.md.
"""
