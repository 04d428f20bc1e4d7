"""Finite MDPs and POMDPs for the theory of chapters 2 and 3, in plain numpy (no simulator).

Conventions: P[s, a, s'] is the probability of moving from s to s' under action a, R[s, a] the expected reward,
O[s, o] the probability of observing o in state s. A deterministic stationary policy is an integer array (S,)
of actions; a non-stationary one over T steps is (T, S). For PSDP (section 3.2) values are averages of the
rewards over the T steps, V = E[(1/T) sum_t R(s_t, a_t)], as in Bagnell et al. (2003), so they lie in [0, 1]
when the rewards do and eq. 3.4 holds in that unit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

_ROW_TOLERANCE = 1e-9


@dataclass(frozen=True)
class FiniteMDP:
    """A finite MDP: transitions P (S, A, S), rewards R (S, A), discount gamma in (0, 1]."""

    P: np.ndarray
    R: np.ndarray
    gamma: float = 1.0

    def __post_init__(self) -> None:
        P, R = np.asarray(self.P, dtype=float), np.asarray(self.R, dtype=float)
        if P.ndim != 3 or P.shape[0] != P.shape[2]:
            raise ValueError(f"P must have shape (S, A, S), got {P.shape}")
        if R.shape != P.shape[:2]:
            raise ValueError(f"R must have shape (S, A) = {P.shape[:2]}, got {R.shape}")
        if (P < 0).any() or not np.allclose(P.sum(axis=2), 1.0, atol=_ROW_TOLERANCE):
            worst = np.abs(P.sum(axis=2) - 1.0).max()
            raise ValueError(f"every row P[s, a, :] must be a probability distribution (rows off by up to {worst:.3g})")
        if not np.isfinite(R).all():
            raise ValueError("R must be finite")
        if not (0.0 < self.gamma <= 1.0):
            raise ValueError(f"gamma must be in (0, 1], got {self.gamma!r}")
        object.__setattr__(self, "P", P)
        object.__setattr__(self, "R", R)

    @property
    def n_states(self) -> int:
        return self.P.shape[0]

    @property
    def n_actions(self) -> int:
        return self.P.shape[1]


def random_mdp(rng: np.random.Generator, n_states: int, n_actions: int, gamma: float = 1.0) -> FiniteMDP:
    """Return an MDP with Dirichlet(1) transition rows and uniform rewards in [0, 1]."""
    P = rng.dirichlet(np.ones(n_states), size=(n_states, n_actions))
    return FiniteMDP(P, rng.uniform(size=(n_states, n_actions)), gamma)


# --- chapter 2: value iteration, Q-learning, beliefs -----------------------------------------------------------

def value_iteration(mdp: FiniteMDP, horizon: int) -> np.ndarray:
    """Return Q_H (S, A) of eq. 2.2: Q_h = R + gamma P max_a' Q_{h-1}, starting from Q_0 = 0."""
    if horizon < 0:
        raise ValueError(f"horizon must be non-negative, got {horizon}")
    Q = np.zeros_like(mdp.R)
    for _ in range(horizon):
        Q = mdp.R + mdp.gamma * mdp.P @ Q.max(axis=1)
    return Q


def greedy_policy(Q: np.ndarray) -> np.ndarray:
    """Return the greedy policy of eq. 2.3, argmax_a Q(s, a), as actions (S,)."""
    return np.asarray(Q).argmax(axis=1)


@dataclass(frozen=True)
class QLearning:
    """Q-learning's final estimate and snapshots of it after `checkpoints` steps."""

    Q: np.ndarray
    checkpoints: np.ndarray
    history: np.ndarray  # (K, S, A)


def q_learning(mdp: FiniteMDP, steps: int, alpha: float = 1.0, epsilon: float = 0.2, seed: int = 0,
               episode_length: int = 100, n_checkpoints: int = 20) -> QLearning:
    """Run tabular Q-learning (eq. 2.5) along epsilon-greedy trajectories and return its estimates.

    The learning rate of a pair decays with its visit count n as alpha / n**0.7 (so its sum diverges and its
    squares converge); each episode starts in a uniformly random state.
    """
    if steps <= 0 or alpha <= 0 or not (0 <= epsilon <= 1) or episode_length <= 0:
        raise ValueError(f"need steps > 0, alpha > 0, 0 <= epsilon <= 1 and episode_length > 0; got steps={steps}, "
                         f"alpha={alpha}, epsilon={epsilon}, episode_length={episode_length}")
    rng = np.random.default_rng(seed)
    S, A = mdp.n_states, mdp.n_actions
    Q, visits = np.zeros((S, A)), np.zeros((S, A))
    cumulative = mdp.P.cumsum(axis=2)
    checkpoints = np.unique(np.geomspace(1, steps, n_checkpoints).astype(int))
    history, next_checkpoint = [], 0
    s = rng.integers(S)
    for step in range(1, steps + 1):
        if step % episode_length == 1:
            s = rng.integers(S)
        a = rng.integers(A) if rng.random() < epsilon else int(Q[s].argmax())
        s_next = min(int(np.searchsorted(cumulative[s, a], rng.random(), side="right")), S - 1)
        visits[s, a] += 1
        target = mdp.R[s, a] + mdp.gamma * Q[s_next].max()
        Q[s, a] += alpha / visits[s, a] ** 0.7 * (target - Q[s, a])
        s = s_next
        if step == checkpoints[next_checkpoint]:
            history.append(Q.copy())
            next_checkpoint = min(next_checkpoint + 1, len(checkpoints) - 1)
    return QLearning(Q, checkpoints, np.array(history))


def belief_update(belief: np.ndarray, action: int, observation: int, P: np.ndarray, O: np.ndarray) -> np.ndarray:
    """Return the belief after taking `action` and seeing `observation` (eq. 2.4, one Bayes step)."""
    predicted = np.asarray(belief, dtype=float) @ P[:, action, :]
    posterior = predicted * O[:, observation]
    total = posterior.sum()
    if total <= 0:
        raise ValueError(f"observation {observation} has probability 0 after action {action} from this belief")
    return posterior / total


def belief_by_enumeration(prior: np.ndarray, actions: Sequence[int], observations: Sequence[int], P: np.ndarray,
                          O: np.ndarray) -> np.ndarray:
    """Return p(s_T | o_1..T, a_0..T-1) by summing over every whole state history (the brute-force check of 2.4)."""
    S = len(prior)
    posterior = np.zeros(S)
    for history in np.ndindex(*(S,) * (len(actions) + 1)):
        p = prior[history[0]]
        for t, (a, o) in enumerate(zip(actions, observations)):
            p *= P[history[t], a, history[t + 1]] * O[history[t + 1], o]
        posterior[history[-1]] += p
    return posterior / posterior.sum()


# --- chapter 3: PEGASUS ---------------------------------------------------------------------------------------

def pegasus_horizon(eps: float, gamma: float, r_max: float) -> int:
    """Return H = log_gamma(eps (1 - gamma) / (2 r_max)), rounded up: truncating there costs at most eps / 2."""
    if not (0 < gamma < 1) or eps <= 0 or r_max <= 0:
        raise ValueError(f"need 0 < gamma < 1, eps > 0 and r_max > 0; got gamma={gamma}, eps={eps}, r_max={r_max}")
    return max(0, math.ceil(math.log(eps * (1 - gamma) / (2 * r_max)) / math.log(gamma)))


def pegasus_value(policy: Callable, step: Callable, scenarios: Sequence, horizon: int, gamma: float) -> float:
    """Return the PEGASUS estimate (eq. 3.3): the mean over scenarios of sum_{t<H} gamma^t r_t.

    A scenario is (s0, u) with u a sequence of at least `horizon` random numbers; `step(s, a, u_t)` returns
    (next state, reward) and is deterministic given u_t, so the estimate is a fixed function of the policy.
    """
    total = 0.0
    for s0, u in scenarios:
        s, discount = s0, 1.0
        for t in range(horizon):
            s, r = step(s, policy(s), u[t])
            total += discount * r
            discount *= gamma
    return total / len(scenarios)


def mdp_step(mdp: FiniteMDP) -> Callable:
    """Return a deterministic simulative model of `mdp`: step(s, a, u) samples s' by inverse CDF at u in [0, 1)."""
    cumulative = mdp.P.cumsum(axis=2)

    def step(s: int, a: int, u: float) -> tuple[int, float]:
        s_next = min(int(np.searchsorted(cumulative[s, a], u, side="right")), mdp.n_states - 1)
        return s_next, mdp.R[s, a]

    return step


def discounted_value(mdp: FiniteMDP, policy: np.ndarray, horizon: int | None = None) -> np.ndarray:
    """Return the exact value (S,) of a stationary policy: infinite-horizon if horizon is None, else over H steps."""
    S = mdp.n_states
    P_pi, R_pi = mdp.P[np.arange(S), policy], mdp.R[np.arange(S), policy]
    if horizon is None:
        if mdp.gamma >= 1:
            raise ValueError("an infinite-horizon value needs gamma < 1")
        return np.linalg.solve(np.eye(S) - mdp.gamma * P_pi, R_pi)
    V = np.zeros(S)
    for _ in range(horizon):
        V = R_pi + mdp.gamma * P_pi @ V
    return V


# --- chapter 3: PSDP and the variational distance -------------------------------------------------------------

def _tail_values(mdp: FiniteMDP, policy: np.ndarray) -> np.ndarray:
    """Return U (T + 1, S): U[t, s] = expected reward sum from step t to T - 1 under `policy` (T, S), undiscounted."""
    T, S = policy.shape
    U = np.zeros((T + 1, S))
    for t in range(T - 1, -1, -1):
        U[t] = mdp.R[np.arange(S), policy[t]] + mdp.P[np.arange(S), policy[t]] @ U[t + 1]
    return U


def policy_value(mdp: FiniteMDP, policy: np.ndarray, s0: int) -> float:
    """Return V_pi(s0) of a non-stationary policy (T, S): the expected mean reward over its T steps."""
    policy = np.asarray(policy)
    return float(_tail_values(mdp, policy)[0, s0] / policy.shape[0])


def state_distributions(mdp: FiniteMDP, policy: np.ndarray, mu0: np.ndarray) -> np.ndarray:
    """Return mu_t (T, S) of eq. 3.6: the distribution of s_t when starting from mu0 and following `policy` (T, S)."""
    policy = np.asarray(policy)
    T, S = policy.shape
    mu = np.zeros((T, S))
    mu[0] = mu0
    for t in range(T - 1):
        mu[t + 1] = mu[t] @ mdp.P[np.arange(S), policy[t]]
    return mu


def d_var(mu: np.ndarray, mu2: np.ndarray) -> float:
    """Return the average variational distance of eq. 3.5: (1/T) sum_t sum_s |mu_t(s) - mu2_t(s)|."""
    mu, mu2 = np.atleast_2d(mu), np.atleast_2d(mu2)
    if mu.shape != mu2.shape:
        raise ValueError(f"distributions must have the same shape, got {mu.shape} and {mu2.shape}")
    return float(np.abs(mu - mu2).sum() / mu.shape[0])


def psdp(mdp: FiniteMDP, mu: np.ndarray, policies: np.ndarray, samples: int | None = None,
         seed: int = 0) -> np.ndarray:
    """Return the non-stationary policy (T, S) of PSDP (Algorithm 1) over the policy class `policies` (K, S).

    Backwards from t = T - 1, pi_t maximises E_{s ~ mu_t}[V_{pi', pi_t+1, ..., pi_T-1}(s)] over the class. With
    `samples` set, that expectation is a Monte Carlo estimate from `samples` rollouts (an approximate argmax);
    otherwise it is exact. The MDP's gamma is not used: PSDP is undiscounted over T steps.
    """
    mu, policies = np.asarray(mu, dtype=float), np.asarray(policies)
    T, S = mu.shape
    if policies.ndim != 2 or policies.shape[1] != S:
        raise ValueError(f"policies must have shape (K, S={S}), got {policies.shape}")
    rng = np.random.default_rng(seed)
    chosen = np.zeros((T, S), dtype=int)
    for t in range(T - 1, -1, -1):
        candidates = [np.vstack([chosen[:t], candidate[None], chosen[t + 1:]]) for candidate in policies]
        if samples is None:
            scores = [mu[t] @ _tail_values(mdp, c)[t] for c in candidates]
        else:
            scores = [_monte_carlo_tail(mdp, c, t, mu[t], samples, rng) for c in candidates]
        chosen[t] = policies[int(np.argmax(scores))]
    return chosen


def _monte_carlo_tail(mdp: FiniteMDP, policy: np.ndarray, t: int, mu_t: np.ndarray, samples: int,
                      rng: np.random.Generator) -> float:
    """Return a Monte Carlo estimate of E_{s ~ mu_t}[reward sum from t to T - 1] under `policy`."""
    cumulative = mdp.P.cumsum(axis=2)
    s = rng.choice(len(mu_t), size=samples, p=mu_t)
    total = np.zeros(samples)
    for k in range(t, policy.shape[0]):
        a = policy[k, s]
        total += mdp.R[s, a]
        s = np.minimum((cumulative[s, a] <= rng.random(samples)[:, None]).sum(axis=1), mdp.n_states - 1)
    return float(total.mean())


def argmax_gaps(mdp: FiniteMDP, mu: np.ndarray, policies: np.ndarray, chosen: np.ndarray) -> np.ndarray:
    """Return, per step t, how far PSDP's choice falls short of the exact best in the class (the eps_t of eq. 3.4).

    In the unit of `policy_value` (mean reward over T steps).
    """
    T = len(chosen)
    gaps = np.zeros(T)
    for t in range(T):
        values = [mu[t] @ _tail_values(mdp, np.vstack([chosen[:t], c[None], chosen[t + 1:]]))[t] for c in policies]
        gaps[t] = (max(values) - mu[t] @ _tail_values(mdp, chosen)[t]) / T
    return gaps


def psdp_bound_slack(mdp: FiniteMDP, mu: np.ndarray, policies: np.ndarray, chosen: np.ndarray,
                     s0: int) -> np.ndarray:
    """Return the slack of eq. 3.4 for every reference policy in the class^T: V_pi - (V_ref - T eps - T d_var).

    eps is the largest argmax gap PSDP made; a negative entry would be a violation of the bound.
    """
    T = len(chosen)
    eps = argmax_gaps(mdp, mu, policies, chosen).max()
    mu0 = np.eye(mdp.n_states)[s0]
    value = policy_value(mdp, chosen, s0)
    slacks = []
    for indices in np.ndindex(*(len(policies),) * T):
        reference = policies[list(indices)]
        bound = policy_value(mdp, reference, s0) - T * eps - T * d_var(mu, state_distributions(mdp, reference, mu0))
        slacks.append(value - bound)
    return np.array(slacks)
