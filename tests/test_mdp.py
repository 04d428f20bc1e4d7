import numpy as np
import pytest

from quadlearn.theory import mdp as M


def two_state_mdp(gamma=0.5):
    """State 0: stay (reward 1) or move to 1 (reward 0.5). State 1: stay (reward 2) or move to 0 (reward 0)."""
    P = np.zeros((2, 2, 2))
    P[0, 0, 0] = P[0, 1, 1] = P[1, 0, 1] = P[1, 1, 0] = 1.0
    R = np.array([[1.0, 0.5], [2.0, 0.0]])
    return M.FiniteMDP(P, R, gamma)


def test_value_iteration_matches_the_hand_solved_two_state_mdp():
    # V(1) = 2 / (1 - 0.5) = 4; from 0, moving gives 0.5 + 0.5 * 4 = 2.5 > staying forever (2), so V(0) = 2.5.
    Q = M.value_iteration(two_state_mdp(), horizon=200)
    np.testing.assert_allclose(Q, [[1 + 0.5 * 2.5, 0.5 + 0.5 * 4], [2 + 0.5 * 4, 0 + 0.5 * 2.5]])
    assert M.greedy_policy(Q).tolist() == [1, 0]
    np.testing.assert_allclose(M.value_iteration(two_state_mdp(), horizon=1), two_state_mdp().R)
    np.testing.assert_allclose(M.value_iteration(two_state_mdp(), horizon=2), [[1.5, 1.5], [3.0, 0.5]])


def test_q_learning_converges_to_value_iterations_q_star():
    problem = M.random_mdp(np.random.default_rng(3), 4, 2, gamma=0.8)
    q_star = M.value_iteration(problem, horizon=400)
    result = M.q_learning(problem, steps=60_000, seed=0)
    assert np.abs(result.Q - q_star).max() < 0.05 * np.abs(q_star).max()
    errors = np.abs(result.history - q_star).max(axis=(1, 2))
    assert errors[-1] < errors[0] / 5


def test_belief_update_agrees_with_bayes_over_whole_histories():
    rng = np.random.default_rng(0)
    P = rng.dirichlet(np.ones(3), size=(3, 2))
    O = rng.dirichlet(np.ones(2), size=3)
    prior = rng.dirichlet(np.ones(3))
    actions, observations = [0, 1, 1, 0], [1, 0, 1, 1]
    belief = prior
    for a, o in zip(actions, observations):
        belief = M.belief_update(belief, a, o, P, O)
    np.testing.assert_allclose(belief, M.belief_by_enumeration(prior, actions, observations, P, O), atol=1e-12)


def test_an_impossible_observation_is_rejected():
    P = np.ones((2, 1, 2)) / 2
    O = np.array([[1.0, 0.0], [1.0, 0.0]])
    with pytest.raises(ValueError, match="observation 1 has probability 0"):
        M.belief_update(np.array([0.5, 0.5]), 0, 1, P, O)


def test_pegasus_estimate_is_a_deterministic_function_that_converges_to_the_true_value():
    rng = np.random.default_rng(1)
    problem = M.random_mdp(rng, 5, 2, gamma=0.9)
    policy = rng.integers(0, 2, size=5)
    horizon = M.pegasus_horizon(0.01, 0.9, 1.0)
    step = M.mdp_step(problem)
    scenarios = [(0, u) for u in rng.random((2000, horizon))]
    first = M.pegasus_value(lambda s: policy[s], step, scenarios, horizon, 0.9)
    assert first == M.pegasus_value(lambda s: policy[s], step, scenarios, horizon, 0.9)
    exact = M.discounted_value(problem, policy)[0]
    assert abs(first - exact) < 0.15
    other = [(0, u) for u in rng.random((2000, horizon))]
    assert first != M.pegasus_value(lambda s: policy[s], step, other, horizon, 0.9)


def test_pegasus_horizon_bounds_the_truncation_error_by_half_eps():
    rng = np.random.default_rng(2)
    for eps in (0.1, 0.01):
        problem = M.random_mdp(rng, 6, 3, gamma=0.95)
        policy = rng.integers(0, 3, size=6)
        horizon = M.pegasus_horizon(eps, 0.95, 1.0)
        truncated = M.discounted_value(problem, policy, horizon)
        assert np.abs(M.discounted_value(problem, policy) - truncated).max() <= eps / 2


def test_psdp_bound_holds_on_seeded_random_mdps():
    rng = np.random.default_rng(0)
    for k in range(100):
        problem = M.random_mdp(rng, 4, 2)
        policies = rng.integers(0, 2, size=(3, 4))
        T = 3
        mu = M.state_distributions(problem, policies[rng.integers(3, size=T)], np.eye(4)[0]) if k % 2 else \
            rng.dirichlet(np.ones(4), size=T)
        chosen = M.psdp(problem, mu, policies, samples=10, seed=k)
        assert M.psdp_bound_slack(problem, mu, policies, chosen, s0=0).min() >= -1e-12


def test_exact_psdp_with_the_policys_own_distributions_matches_the_best_of_the_class():
    rng = np.random.default_rng(5)
    problem = M.random_mdp(rng, 3, 2)
    policies = np.array([[0, 0, 0], [1, 1, 1], [0, 1, 0]])
    T = 1
    mu0 = np.eye(3)[0][None]
    chosen = M.psdp(problem, mu0, policies)
    best = max(M.policy_value(problem, p[None], 0) for p in policies)
    assert M.policy_value(problem, chosen, 0) == pytest.approx(best)
    assert M.argmax_gaps(problem, mu0, policies, chosen).max() == pytest.approx(0.0)
    assert T == len(chosen)


def test_d_var_of_identical_is_zero_and_of_disjoint_is_two():
    mu = np.array([[0.2, 0.8, 0.0], [1.0, 0.0, 0.0]])
    assert M.d_var(mu, mu) == 0.0
    assert M.d_var(np.array([[1.0, 0.0]]), np.array([[0.0, 1.0]])) == 2.0
    with pytest.raises(ValueError, match="same shape"):
        M.d_var(mu, mu[:1])


@pytest.mark.parametrize("P, R, gamma, message", [
    (np.ones((2, 1, 2)), np.zeros((2, 1)), 1.0, "probability distribution"),
    (np.ones((2, 1, 3)) / 3, np.zeros((2, 1)), 1.0, r"shape \(S, A, S\)"),
    (np.ones((2, 1, 2)) / 2, np.zeros((2, 2)), 1.0, r"R must have shape"),
    (np.ones((2, 1, 2)) / 2, np.zeros((2, 1)), 0.0, r"gamma must be in \(0, 1\]"),
    (np.ones((2, 1, 2)) / 2, np.zeros((2, 1)), 1.5, r"gamma must be in \(0, 1\]"),
])
def test_bad_mdps_are_rejected(P, R, gamma, message):
    with pytest.raises(ValueError, match=message):
        M.FiniteMDP(P, R, gamma)


@pytest.mark.parametrize("kwargs", [{"eps": 0.0, "gamma": 0.9, "r_max": 1.0}, {"eps": 0.1, "gamma": 1.0, "r_max": 1.0},
                                    {"eps": 0.1, "gamma": 0.9, "r_max": -1.0}])
def test_bad_pegasus_horizon_arguments_are_rejected(kwargs):
    with pytest.raises(ValueError, match="need 0 < gamma < 1"):
        M.pegasus_horizon(**kwargs)


def test_bad_q_learning_and_horizon_arguments_are_rejected():
    with pytest.raises(ValueError, match="need steps > 0"):
        M.q_learning(two_state_mdp(), steps=0)
    with pytest.raises(ValueError, match="horizon must be non-negative"):
        M.value_iteration(two_state_mdp(), horizon=-1)
    with pytest.raises(ValueError, match=r"policies must have shape \(K, S=2\)"):
        M.psdp(two_state_mdp(), np.ones((1, 2)) / 2, np.zeros((2, 3), dtype=int))


def test_mdp_module_stands_alone():
    import subprocess
    import sys
    code = "import sys, quadlearn.theory.mdp; sys.exit('mujoco' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
