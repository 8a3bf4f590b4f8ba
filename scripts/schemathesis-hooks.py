"""Schemathesis hooks for scripts/schemathesis: bound what would hold the world for long.

`POST /api/sim/step` runs up to 1,000,000 steps before it answers (a minute or more on this
machine, with the sim thread busy all that time). It stays in the run, with every body the
generator makes, except that a valid request for more than STEP_BOUND steps asks for
STEP_BOUND: the answer is the same kind (200, or 409 when running), and the run stays short.
"""

import schemathesis

STEP_BOUND = 1000
MAX_STEP_REQUEST = 1_000_000


@schemathesis.hook
def map_case(context, case):
    if case.operation.path == "/api/sim/step" and isinstance(case.body, dict):
        steps = case.body.get("steps")
        if type(steps) is int and STEP_BOUND < steps <= MAX_STEP_REQUEST:
            case.body = {**case.body, "steps": STEP_BOUND}
    return case
