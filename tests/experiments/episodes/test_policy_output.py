"""Every policy's output is checked the same way on every path: an action id outside
the action space, a behaviour code outside the policy's, or either left unwritten by a
kernel, is refused in one line naming the policy, the robot, the step and the value;
a kernel that breaks the compiled step's contract is named when the team is built."""

from __future__ import annotations

import textwrap

import pytest

from experiments.episodes.episode import simulate
from experiments.episodes.policy_errors import PolicyError

#: A batch policy whose every robot goes forward under code 0, but for one robot at one
#: step, which gets the planned action and code (or leaves one of them unwritten), on
#: the batched path (act_batch) and in its kernel alike.
SCRIPTED = textwrap.dedent(
    """
    import os

    import numpy as np
    from numba import njit

    from agents import BatchPolicy


    @njit
    def act(state, readings, actions, codes):
        counter, plan = state
        counter[0] += 1
        for i in range(actions.shape[0]):
            odd = i == plan[0] and counter[0] == plan[1]
            if odd and plan[4] == 3:  # a fault in the kernel's own code
                counter[0] = counter[0] // (plan[4] - 3)
            if not (odd and plan[4] == 1):
                actions[i] = plan[2] if odd else 0
            if not (odd and plan[4] == 2):
                codes[i] = plan[3] if odd else 0
        return counter, plan


    class Scripted(BatchPolicy):
        name = "scripted"
        behaviours = ("go", "other")

        def on_reset(self):
            # robot, step, action, code, unwritten (0 none, 1 action, 2 code; 3: the
            # kernel divides by zero)
            plan = [int(v) for v in os.environ["SCRIPTED_PLAN"].split(",")]
            self.state = (np.zeros(1, np.int64), np.array(plan, np.int64))

        def act_batch(self, observations):
            counter, plan = self.state
            counter[0] += 1
            actions = np.zeros(self.n_robots, np.int64)
            self.behaviour_codes = np.zeros(self.n_robots, np.int64)
            if counter[0] == plan[1]:
                # its row of the planned robot: the team's, or its own on the per-robot path
                for row, robot_id in enumerate(self.robot_ids):
                    if robot_id == f"robot_{plan[0]}":
                        actions[row], self.behaviour_codes[row] = plan[2], plan[3]
            return actions

        def kernel(self):
            return act, self.state

        def take_state(self, state):
            self.state = state
    """
)
WORLD = {"n_robots": 3, "width": 16, "height": 16, "n_type_a": 3, "n_type_b": 1,
         "n_obstacles": 0, "goal_length": 4, "max_cycles": 50}  # fmt: skip
N_ACTIONS = 6 * 4  # six motions × the default four deposit levels


@pytest.fixture(scope="module")
def scripted_module(tmp_path_factory):
    """A folder holding ``scripted.py``: one module, so its kernel compiles once."""
    folder = tmp_path_factory.mktemp("scripted")
    (folder / "scripted_policy.py").write_text(SCRIPTED)
    return folder


@pytest.fixture
def scripted(scripted_module, monkeypatch):
    """``scripted(plan)``: the team spec of a Scripted policy following ``plan``."""
    monkeypatch.syspath_prepend(str(scripted_module))

    def make(plan) -> str:
        monkeypatch.setenv("SCRIPTED_PLAN", ",".join(str(v) for v in plan))
        return "scripted_policy:Scripted"

    return make


@pytest.mark.parametrize("path", ["compiled", "batched", "per_robot"])
@pytest.mark.parametrize(
    ("action", "code", "expected"),
    [
        (50, 0, "action 50 is outside Discrete(24): an action id is 0…23"),
        (-3, 0, "action -3 is outside Discrete(24): an action id is 0…23"),
        (N_ACTIONS, 0, "action 24 is outside Discrete(24): an action id is 0…23"),
        (0, 2, "behaviour code 2 is outside the policy's 2 behaviours (0…1)"),
        (0, -5, "behaviour code -5 is outside the policy's 2 behaviours (0…1)"),
    ],
)
def test_a_bad_action_or_code_is_refused_in_one_line_on_every_path(
    scripted, path, action, code, expected
):
    team = scripted([1, 7, action, code, 0])
    with pytest.raises(PolicyError) as caught:
        simulate(WORLD, team, 0, path=path)
    message = str(caught.value)
    assert "\n" not in message
    assert message == f"policy 'scripted' of robot_1 at step 7: {expected}", message


@pytest.mark.parametrize(("unwritten", "what"), [(1, "action"), (2, "behaviour code")])
def test_a_kernel_that_leaves_a_decision_unwritten_is_refused(scripted, unwritten, what):
    team = scripted([2, 4, 0, 0, unwritten])
    expected = f"of robot_2 at step 4: the kernel left the robot's {what} unwritten$"
    with pytest.raises(PolicyError, match=expected):
        simulate(WORLD, team, 0, path="compiled")


def test_a_kernel_that_raises_in_compiled_code_is_one_line_naming_its_policy(scripted):
    with pytest.raises(PolicyError) as caught:
        simulate(WORLD, scripted([1, 7, 0, 0, 3]), 0, path="compiled")
    assert str(caught.value).startswith(
        "policy 'scripted' of its team (in the compiled step): ZeroDivisionError"
    ), caught.value
    assert "\n" not in str(caught.value)


def test_good_decisions_run_and_agree_on_both_paths(scripted):
    team = scripted([1, 7, 5, 1, 0])  # a legal odd step: turn under code 1
    compiled, _ = simulate(WORLD, team, 0, path="compiled")
    batched, _ = simulate(WORLD, team, 0, path="batched")
    assert compiled == batched and compiled.steps == 50
    assert compiled.robots[1].behaviours == {"go": 49, "other": 1}


BROKEN = textwrap.dedent(
    """
    import numpy as np
    from numba import njit

    from agents import BatchPolicy


    def plain(state, readings, actions, codes):
        return state


    @njit
    def fine(state, readings, actions, codes):
        return state


    @njit
    def three(state, readings, actions):
        return state


    class Broken(BatchPolicy):
        name = "broken"
        behaviours = ("go",)
        offer = None

        def act_batch(self, observations):
            self.behaviour_codes = np.zeros(self.n_robots, np.int64)
            return np.zeros(self.n_robots, np.int64)

        def kernel(self):
            return {offer}
    """
)


@pytest.mark.parametrize(
    ("offer", "expected"),
    [
        ("plain, ()", "kernel()'s act 'plain' is not a numba function: decorate it with"),
        ("fine, [np.zeros(3)]", "kernel()'s state must be a tuple of arrays, not list"),
        ("fine, (np.zeros(3), {'a': 1})", "kernel()'s state holds a dict at state[1]"),
        ("fine, ((np.zeros(2, dtype=object),),)", "holds an object array at state[0][0]"),
        ("fine", "kernel() must return (act, state), not CPUDispatcher"),
        ("three, ()", "its kernel does not compile in the episode loop (state = act(state, "),
    ],
)
def test_a_kernel_breaking_the_contract_is_named_in_one_line(tmp_path, monkeypatch, offer,
                                                              expected):  # fmt: skip
    monkeypatch.syspath_prepend(str(tmp_path))
    name = f"broken_{abs(hash(offer))}"
    (tmp_path / f"{name}.py").write_text(BROKEN.format(offer=offer))
    with pytest.raises(TypeError) as caught:
        simulate(WORLD, f"{name}:Broken", 0, path="compiled")
    message = str(caught.value)
    assert "\n" not in message and message.startswith("policy 'broken': "), message
    assert expected in message, message
    # the batched path does not need a kernel: it runs
    record, _ = simulate(WORLD, f"{name}:Broken", 0, path="batched")
    assert record.steps == 50
