"""Fast Downward's named search configurations, apart from the engine so that the command
line can list them without importing the engine (start-up time counts)."""

EXTRA = "fd"  # pip install 'probplan[fd]'
_LAMA_FIRST = (
    "let(hlm, eval_modify_costs(landmark_sum(lm_factory=lm_reasonable_orders_hps(lm_rhw()),"
    "pref=false),cost_type=one),let(hff, eval_modify_costs(ff(),cost_type=one),"
    "lazy_greedy([hff,hlm],preferred=[hff,hlm],cost_type=one,reopen_closed=false)))"
)
# name -> FD search string.  lama-first is FD's driver alias of that name, word for word;
# gbfs-ff and lazy-gbfs-ff are probplan's gbfs and lazy-gbfs defaults (hFF counting actions,
# its preferred operators); astar-* are optimal (LM-cut and h^max refuse conditional effects
# and axioms: FD exits 34, and so does probplan)
CONFIGS: dict[str, str] = {
    "lama-first": _LAMA_FIRST,
    "gbfs-ff": "let(hff, eval_modify_costs(ff(), cost_type=one), "
    "eager_greedy([hff], preferred=[hff], cost_type=one))",
    "lazy-gbfs-ff": "let(hff, eval_modify_costs(ff(), cost_type=one), "
    "lazy_greedy([hff], preferred=[hff], cost_type=one))",
    "astar-lmcut": "astar(lmcut())",
    "astar-blind": "astar(blind())",
    "astar-hmax": "astar(hmax())",
}
DEFAULT_CONFIG = "lama-first"
