"""Rollout over CN: a planner that tries each deciding agent's best few moves ahead, one agent at a time.

Multiagent rollout (Bertsekas, "Multiagent rollout algorithms and reinforcement learning", 2019):
at every decision point the joint action starts as CN's (``warehouse.heuristics.coordinated_nearest``).
Then each deciding agent in turn, AGVs first, tries its ``candidates`` best locations by CN's own
score. Each try copies the env (``PTGEnv.clone``), steps the joint action with that agent's move
replaced, plays CN to the end of the episode (or for ``horizon_s`` simulated seconds) and keeps the
move if the copy ends sooner (or, with a horizon, picked more lines by then). Later agents see the
earlier agents' kept moves. Every try includes CN's own move, so on an env whose only randomness is
drawn the same way in every copy the rollout never does worse than CN over the episode (the cost
improvement property); the shipped PTG layouts have no random pick times, so there it is exact.

By default the copies replay the episode's own future: the orders no AGV holds yet are the real
ones, which no observation shows. ``future_orders="resampled"`` makes the planner honest about that:
at each decision it draws ``future_samples`` fresh sets of those orders from the layout's order
profile, and each try of that decision plays every set and scores the mean (the same sets for every
try: common random numbers keep the tries comparable). ``future_orders="none"`` plays the copies
with an empty queue: no draw, no noise, but blind to the work still to come. ``depart_z`` makes
a resampled planner keep its current move unless another one's paired gain over the draws is
that many standard errors above zero: without it the best of a few noisy scores is often a worse
move than CN's, and the planner falls below CN (``benchmarks/results/ptg_rollout_future_orders.txt``).

Every decision plays out several copies of the episode ahead. Where the C++ extension is built the
copies are played there (``warehouse.heuristics.rollout_native``; random pick times and
replenishment included, drawn from copies of the env's own generator), with the same lines and
clock as the Python copies to the bit, about 10-30x faster per try
(``benchmarks/results/ptg_rollout_try.txt``); ``engine="python"`` plays them in Python,
``engine="native"`` refuses to fall back to Python when the extension is missing. ``threads``
shares the C++ tries of each tried move (one per draw of the future orders) among that many
threads (0: all the hardware's); the planner makes the same moves for any count. It stays 1 by
default, as a sweep already runs one episode per core.

``side_by_side=True`` tries every deciding agent's moves against CN's joint move at once instead of
one agent after another (``candidate_gains``, the lookahead features of ``warehouse.learn.lookahead``),
and each agent takes its best tried move where the gain clears ``depart_z``: the moves those features
point to, with the same tries a learner reading them is given. ``gains="sequential"`` gives a learner
the sequential planner's own tries instead (each agent's gains with the agents before it on their kept
moves), the planner's moves unchanged. On PTG Medium with 5 candidates, 150 s
tries and 16 draws it makes about 0.6% less than the sequential planner (1,356 against 1,364 lines/h,
+11.0% and +11.6% over FM on the same 100 episodes; with ``certain="lines"`` 1,343, +9.9%;
``benchmarks/results/train_ptg_lookahead.txt``): an agent's best move given the moves the agents before
it keep is better than its best against CN's.
Where the future is certain (every order taken, or known orders) ``certain="sure"`` (the default) gives
a tried move +8 / -8 where the planner's order (more lines, then less time) ranks it better / worse, so
the gains clear a learner's bar exactly where the sequential planner departs; ``certain="lines"`` keeps
the gain in lines that sessions 18-19's learners read.

For probes and policies built on the planner: ``last_plan`` holds the last decision's ``Plan`` (CN's move,
the move kept, the gains, the moves tried, whether the future was certain), and ``candidates_of`` names the
moves the side-by-side tries would try without trying them.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from warehouse.heuristics.coordinated_nearest import CoordinatedNearest
from warehouse.heuristics.rollout_native import NativeTries, future_orders as native_future, unsupported_reason


class Plan(NamedTuple):
    """What one decision's tries made: CN's joint move, the joint move kept, the gains (None where ``act``
    made the plan: it computes none) and ``tried``, per kind bool [n_agents, n_actions], the moves tried
    besides each agent's CN move; ``certain``: whether the tries played the real future
    (``future_is_certain``), None where nothing was tried."""

    cn: dict
    kept: dict
    gains: dict | None
    tried: dict
    certain: bool | None


class RolloutCN:
    FUTURE_ORDERS = ("known", "resampled", "none")
    ENGINES = ("auto", "native", "python")
    GAINS = ("side_by_side", "sequential")   # how candidate_gains tries the deciding agents
    CERTAIN = ("sure", "lines")   # a gain where the future is certain: +-8 as the planner departs, or in lines

    def __init__(self, candidates: int = 3, weight: float = 2.0, horizon_s: float | None = None,
                 future_orders: str = "known", future_samples: int = 1, depart_z: float = 0.0,
                 engine: str = "auto", threads: int = 1, side_by_side: bool = False,
                 gains: str = "side_by_side", certain: str = "sure") -> None:
        if engine not in self.ENGINES:
            raise ValueError(f"engine must be one of {', '.join(self.ENGINES)}, got {engine!r}")
        if gains not in self.GAINS:
            raise ValueError(f"gains (how candidate_gains tries the agents) must be one of {', '.join(self.GAINS)}, "
                             f"got {gains!r}")
        if certain not in self.CERTAIN:
            raise ValueError(f"certain (the gains where the future is certain) must be one of "
                             f"{', '.join(self.CERTAIN)}, got {certain!r}")
        if gains == "sequential" and side_by_side:
            raise ValueError("gains=sequential tries the agents one after another, as the sequential planner "
                             "does: it cannot go with side_by_side=true")
        if int(future_samples) < 1:
            raise ValueError(f"future_samples (draws of the future orders per decision) must be >= 1, got {future_samples}")
        if not depart_z >= 0:
            raise ValueError(f"depart_z (standard errors a move's gain must clear) must be >= 0, got {depart_z}")
        if future_orders not in self.FUTURE_ORDERS:
            raise ValueError(f"future_orders must be one of {', '.join(self.FUTURE_ORDERS)}, got {future_orders!r}")
        if future_orders != "resampled" and int(future_samples) != 1:
            raise ValueError(f"future_samples draws the future orders: it needs future_orders=resampled "
                             f"(got future_orders={future_orders})")
        if depart_z and (future_orders != "resampled" or int(future_samples) < 2):
            raise ValueError("depart_z weighs a move's gain against the spread of the draws: it needs "
                             "future_orders=resampled and future_samples >= 2")
        if int(threads) < 0:
            raise ValueError(f"threads (C++ threads that share one decision's tries; 0 = all) must be >= 0, got {threads}")
        if int(candidates) < 1:
            raise ValueError(f"candidates (locations tried per deciding agent) must be >= 1, got {candidates}")
        if horizon_s is not None and not horizon_s > 0:
            raise ValueError(f"horizon_s (simulated seconds each try plays) must be > 0 or None, got {horizon_s}")
        self.candidates, self.horizon_s = int(candidates), horizon_s
        self.future_orders, self.future_samples = future_orders, int(future_samples)
        self.depart_z = float(depart_z)
        self.engine, self.weight = engine, float(weight)
        self.threads = int(threads)   # the tries of one move against every draw share them; same moves for any count
        self.side_by_side = bool(side_by_side)
        self.gains = gains
        self.certain = certain   # "lines": sessions 18-19's gains, kept so their checkpoints replay their records
        self._native: NativeTries | None = None   # set at reset when the copies are played in C++
        self._snapshot = None                      # this decision's state, for its native tries
        self._rng: np.random.Generator | None = None   # draws the resampled future orders
        self._futures: list = [None]   # per decision: the future orders each try plays (None = the real ones)
        self.base = CoordinatedNearest(weight)      # chooses on the real env
        self._player = CoordinatedNearest(weight)   # plays the copies: rebound to each one
        self.env = None
        self.tries = 0
        # None, or a list that act() extends with one entry per agent whose alternatives it tried:
        # (kind, agent, CN's move, the moves tried besides it, CN's score of CN's move and of each tried one,
        # the move kept). For probes of where and why the planner departs from CN.
        self.trace: list[tuple] | None = None
        self.last_plan: Plan | None = None   # the last decision's Plan (act or lookahead), for probes

    def reset(self, env, seed: int | None = None) -> None:
        self.base.reset(env, seed)
        self._player.reset(env, seed)
        self.env = env
        self._native = None
        if self.engine != "python":
            reason = unsupported_reason(env)
            if reason is None:
                self._native = NativeTries(env, self.weight)
            elif self.engine == "native":
                raise ValueError(f"rollout engine=native cannot play this episode: {reason}; use engine=python or auto")
        # Its own stream, apart from the env's, so the real episode draws what it would draw without the planner.
        self._rng = np.random.default_rng(None if seed is None else [int(seed), 0x0DE5])

    def act(self, obs: dict[str, np.ndarray], mask: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        if self.env is None:
            raise RuntimeError("call reset(env, seed) before act()")
        if self.side_by_side:
            return self._act_side_by_side(obs, mask)
        return self._sequential(obs, mask)[1]

    def _sequential(self, obs, mask, gains: dict[str, np.ndarray] | None = None):
        """(CN's joint move, the joint move kept): each deciding agent in turn tries its moves, the agents
        before it on the moves they kept. With ``gains``, each tried move's paired gain over the agent's
        CN move (the earlier agents on their kept moves) is written there, as ``candidate_gains`` gives it."""
        actions = self.base.act(obs, mask)
        cn = {k: v.copy() for k, v in actions.items()}
        tried_moves = {k: np.zeros(np.shape(mask[k]), bool) for k in mask}
        choices = self._choices(mask) if self.candidates > 1 else []
        best = None
        if choices:
            self._start_decision()
        for kind, i, score in choices:
            tried = self._tried(kind, i, score, actions)
            if not tried:
                continue
            if best is None:
                best = self._value(actions)
            cn_move, reference = int(actions[kind][i]), best
            tried_moves[kind][i, tried] = True
            for a in tried:
                trial = with_move(actions, kind, i, a)
                value = self._value(trial)
                if gains is not None:
                    gains[kind][i, a] = self.move_gain(value, reference)
                if self._better(value, best):
                    best, actions = value, trial
            if self.trace is not None:
                scores = [float(score[m - 1]) if m > 0 else float("nan") for m in (cn_move, *tried)]
                self.trace.append((kind, i, cn_move, tuple(tried), tuple(scores), int(actions[kind][i])))
        self.last_plan = Plan(cn, actions, gains, tried_moves, None if best is None else self.future_is_certain)
        return cn, actions

    def candidate_gains(self, obs: dict[str, np.ndarray], mask: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """What the tries say of each deciding agent's best few moves, for a learner to read (lookahead
        features): per kind float32 [n_agents, n_actions], at each tried location the paired gain in lines
        of that agent's move over CN's, every other agent keeping CN's move, in standard errors over the
        draws of the future orders (``depart_z``'s measure); 0 at CN's own move and where nothing was tried.
        By default (``gains="side_by_side"``), unlike ``act``, the agents are tried side by side, not one
        after another: the learner's other agents need not make the moves the planner kept
        (``gains="sequential"``: see ``lookahead``). Where the future is certain (known orders, or every
        order taken) a gain is +8 or -8, by more lines then less time, as the planner departs
        (``move_gain``); a single random draw gives the gain in lines itself: there is no spread to divide by."""
        return self.lookahead(obs, mask)[1]

    def candidates_of(self, obs: dict[str, np.ndarray], mask: dict[str, np.ndarray]) -> tuple[dict, list]:
        """(CN's joint move, [(kind, agent, CN's score per location, the moves tried besides its CN move)]): what
        the side-by-side tries of this decision would try, every other agent on CN's move, without trying
        anything (no copy is played, no future drawn). For policies and probes that score the same moves
        another way."""
        if self.env is None:
            raise RuntimeError("call reset(env, seed) before candidates_of()")
        actions = self.base.act(obs, mask)
        choices = self._choices(mask) if self.candidates > 1 else []
        return actions, [(kind, i, score, tried) for kind, i, score in choices
                         if (tried := self._tried(kind, i, score, actions))]

    def lookahead(self, obs: dict[str, np.ndarray], mask: dict[str, np.ndarray]) -> tuple[dict, dict]:
        """(CN's joint move, ``candidate_gains``): the move each gain is measured against, with the gains.

        With ``gains="sequential"`` the agents are tried one after another, as ``act`` tries them: each
        agent's gains are over its CN move with the agents tried before it on the moves the planner kept
        (so a learner that makes those moves reads what the sequential planner reads)."""
        if self.env is None:
            raise RuntimeError("call reset(env, seed) before candidate_gains()")
        if self.gains == "sequential":
            gains = {k: np.zeros(np.shape(mask[k]), np.float32) for k in mask}
            return self._sequential(obs, mask, gains)[0], gains
        return self._gains(obs, mask)

    def _act_side_by_side(self, obs: dict[str, np.ndarray], mask: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Every deciding agent takes its tried move of the largest gain (``candidate_gains``) where that gain
        clears ``depart_z`` standard errors (is above 0 without it), CN's move elsewhere; a picker keeps
        CN's move where another picker already goes to that location."""
        self._gains(obs, mask)
        return self.last_plan.kept

    def _side_by_side_choice(self, cn: dict[str, np.ndarray], gains: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """``_act_side_by_side``'s joint move from CN's and the side-by-side gains (no tries)."""
        actions = {k: v.copy() for k, v in cn.items()}
        bar = self.depart_z if len(self._futures) > 1 else 0.0
        for kind in ("agv", "picker"):
            for i in range(len(actions[kind])):
                a = int(np.argmax(gains[kind][i]))
                if gains[kind][i, a] <= bar:   # bar >= 0: only a gain departs
                    continue
                if kind == "picker" and a in np.delete(actions["picker"], i):
                    continue
                actions[kind][i] = a
        return actions

    def _gains(self, obs, mask) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """CN's joint move and ``candidate_gains``'s gains (side by side); the plan in ``last_plan``."""
        gains = {k: np.zeros(np.shape(mask[k]), np.float32) for k in mask}
        tried_moves = {k: np.zeros(np.shape(mask[k]), bool) for k in mask}
        actions = self.base.act(obs, mask)
        choices = self._choices(mask) if self.candidates > 1 else []
        self._futures = [None]
        best = None
        if choices:
            self._start_decision()
        for kind, i, score in choices:
            tried = self._tried(kind, i, score, actions)
            if not tried:
                continue
            if best is None:
                best = self._value(actions)
            tried_moves[kind][i, tried] = True
            for a in tried:
                gains[kind][i, a] = self.move_gain(self._value(with_move(actions, kind, i, a)), best)
        self.last_plan = Plan(actions, self._side_by_side_choice(actions, gains), gains, tried_moves,
                              None if best is None else self.future_is_certain)
        return actions, gains

    def _choices(self, mask: dict[str, np.ndarray]) -> list[tuple[str, int, np.ndarray]]:
        """(kind, agent, CN's score of each location: lower is tried first) for every agent with a location
        to choose; read after ``base.act`` on this step."""
        base = self.base
        m_agv, m_pk = np.asarray(mask["agv"]) != 0, np.asarray(mask["picker"]) != 0
        choices = []
        walk = base.picker_walk()
        for v in range(m_agv.shape[0]):
            score = base.agv_scores(v, m_agv[v, 1:], walk)
            if score is not None:
                choices.append(("agv", v, score))
        there = base.agv_there()
        for p in np.flatnonzero(m_pk[:, 1:].any(1)):
            choices.append(("picker", int(p), base.pick_starts(int(p), m_pk[p, 1:], there)))
        return choices

    def _tried(self, kind: str, i: int, score: np.ndarray, actions: dict[str, np.ndarray]) -> list[int]:
        """The moves tried besides agent i's current one: its best ``candidates - 1`` others by CN's score."""
        if kind == "picker":   # a location another picker holds this step would turn this move into a no-op
            others = np.delete(actions["picker"], i)
            score = score.copy()
            score[others[others > 0] - 1] = np.inf
        order = np.argsort(score, kind="stable")[:self.candidates]
        tried = [int(loc) + 1 for loc in order if np.isfinite(score[loc]) and int(loc) + 1 != actions[kind][i]]
        return tried[:self.candidates - 1]

    def _start_decision(self) -> None:
        self._futures = self._draw_futures()
        self._snapshot = None   # taken at this decision's first native try

    def _value(self, actions: dict[str, np.ndarray]) -> np.ndarray:
        """[draws, 2]: (lines picked, -seconds) at the end of copies that step ``actions``, then play CN,
        one row per draw of this decision's future orders."""
        if self._native is None:
            return np.array([self._play_copy(actions, future) for future in self._futures])
        if self._snapshot is None:
            lines = None if None in self._futures else max(len(f[1]) for f in self._futures)
            self._snapshot = self._native.snapshot(self.env, future_lines=lines)
        self.tries += len(self._futures)
        return self._native.play_many(self._snapshot, actions, self._futures, self.horizon_s, self.threads)

    @property
    def future_is_certain(self) -> bool:
        """Whether this decision's tries play the real future: known orders, or every order taken (one copy
        per try, no draws)."""
        return len(self._futures) == 1 and self._futures[0] is None

    def move_gain(self, trial: np.ndarray, reference: np.ndarray) -> float:
        """A tried move's gain over the reference move, as the lookahead gains give it: ``paired_gain`` over this
        decision's draws; where the future is certain (known orders, or every order taken: the one copy plays
        the real future), +8 / -8 where the move is better / worse by ``_better``'s order (more lines, then
        less time) and 0 where it changes nothing, so that a certain gain clears any bar, as the planner
        departs on it (``certain="lines"``: the gain in lines, as sessions 18-19 read it: a one-line gain
        read 1 there, below a bar of 2, and a gain in time alone 0)."""
        if self.certain == "sure" and self.future_is_certain:
            t, r = tuple(trial.mean(0)), tuple(reference.mean(0))
            return 8.0 if t > r else (-8.0 if t < r else 0.0)
        return paired_gain(trial, reference)

    def _better(self, trial: np.ndarray, best: np.ndarray) -> bool:
        """Is the tried move's outcome better than the kept one's? By the mean over draws: more lines, then
        less time. With ``depart_z`` and several draws, its mean gain in lines must also clear ``depart_z``
        standard errors of the paired gains, so noise in the draws rarely moves the planner off its move."""
        if self.depart_z > 0 and len(trial) > 1:
            gain = trial[:, 0] - best[:, 0]
            return bool(gain.mean() > self.depart_z * gain.std(ddof=1) / np.sqrt(len(gain)))   # so also > 0
        return tuple(trial.mean(0)) > tuple(best.mean(0))


    def _play_copy(self, actions: dict[str, np.ndarray], future: tuple[list, list] | None) -> tuple[float, float]:
        self.tries += 1
        twin = self.env.clone(observing=False)   # CN reads the env, never the observations
        if future is not None:
            self._replace_future(twin.sim, *future)
        player = self._player
        player.follow(twin)
        batch = twin.step(actions)
        stop = None if self.horizon_s is None else twin.sim.t + self.horizon_s
        while not batch.done and (stop is None or twin.sim.t < stop):
            batch = twin.step(player.act(batch.obs, batch.mask))
        return float(twin.sim.lines_done), -float(twin.sim.t)

    def _draw_futures(self) -> list:
        """This decision's future orders, one entry per copy of each try: [None] (the real ones) when known or
        when every order is taken, an empty queue for "none", else ``future_samples`` fresh draws. In the form
        the tries take: (locations, units) lists for the Python copies, flat arrays for the C++ tries.

        Each draw uses the episode's own pick probability per item location (``PTGEnv.item_weights``):
        with ranked popularity the planner knows where the popular items are stored, as the warehouse
        does, and redraws only which orders come."""
        native = self._native is not None
        if self.future_orders == "none":
            return [native_future([], [])] if native else [([], [])]
        env = self.env
        left = env.sim.n_orders - env.sim.next_order
        if self.future_orders == "known" or left <= 0:
            return [None]
        draw = env.sampler.sample_given_flat if native else env.sampler.sample_given
        return [draw(env.item_weights, left, self._rng) for _ in range(self.future_samples)]

    @staticmethod
    def _replace_future(sim, locs: list, units: list) -> None:
        k = sim.next_order
        sim.orders_locs = list(sim.orders_locs[:k]) + list(locs)
        sim.orders_units = list(sim.orders_units[:k]) + list(units)
        sim.n_orders = len(sim.orders_locs)   # "none": the copy ends when the orders already taken are done
        sim.lines_total = int(sum(len(o) for o in sim.orders_locs))


def with_move(actions: dict[str, np.ndarray], kind: str, i: int, move: int) -> dict[str, np.ndarray]:
    """A copy of the joint move ``actions`` with agent i of ``kind`` making ``move``."""
    trial = {k: v.copy() for k, v in actions.items()}
    trial[kind][i] = move
    return trial


def paired_gain(trial: np.ndarray, best: np.ndarray) -> float:
    """The mean gain in lines of ``trial`` over ``best`` ([draws, 2] outcomes of ``RolloutCN._value``), in
    standard errors of the paired gains with several draws (0 when every draw gains the same, as a move
    that changes nothing does; +-8 standard errors beyond that, where one more draw moves nothing), the
    gain in lines with one."""
    gain = trial[:, 0] - best[:, 0]
    if len(gain) == 1:
        return float(gain[0])
    se = gain.std(ddof=1) / np.sqrt(len(gain))
    if se == 0:
        return 0.0 if gain.mean() == 0 else float(np.sign(gain.mean()) * 8.0)
    return float(np.clip(gain.mean() / se, -8.0, 8.0))
