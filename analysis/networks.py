"""Temporal interaction networks of a run, read from the store (NetworkX).

Three networks per run: the proximity network of the ``contacts`` table (who could talk to
whom, and for how long), the game network of the ``games`` table (who actually spoke to
whom) and, for one word, its spreading tree (who first gave it to whom). Measures of how
the swarm's split between the sources shows in these networks (modularity, assortativity
and the share of A-B contact by commitment) are pure functions of NetworkX graphs, so they
can be checked on hand-made graphs; the store-readers only build the graphs.
"""

from __future__ import annotations

import heapq
import math
from collections import Counter, defaultdict

import networkx as nx
import numpy as np
import pandas as pd
from networkx.algorithms.community import modularity

from abm.store import Store

COMMITTED = ("A", "B")
UNCOMMITTED = "U"


# ---------------------------------------------------------------------- commitments
def states_from_events(events: pd.DataFrame, n_robots: int, t: float,
                       initial: dict[int, str] | None = None) -> dict[int, str]:
    """Each robot's commitment at ``t`` from commitment events (columns t, robot, new_state).

    Every robot starts uncommitted (or as ``initial`` says: locked populations start
    committed); an event at exactly ``t`` counts (as in the selected source at an instant,
    README *Tables*). Events at the same instant keep their order.
    """
    states = dict.fromkeys(range(n_robots), UNCOMMITTED)
    states.update(initial or {})
    if events.empty:
        return states
    past = events[events.t <= t].sort_values("t", kind="stable")
    for robot, new_state in zip(past.robot, past.new_state, strict=True):
        states[int(robot)] = new_state
    return states


def initial_states(run: dict) -> dict[int, str]:
    """Commitments at t = 0: all U, except locked committed populations (docs/model.md §8)."""
    if run.get("locked") == "committed":
        p = int(run["locked_p"])
        return {r: ("A" if r < p else "B") for r in range(int(run["n_robots"]))}
    return {}


def states_at(store: Store, run_id: str, t: float) -> dict[int, str]:
    """Each robot's commitment (U, A, B) at time ``t`` of a run."""
    run = _run_row(store, run_id)
    return states_from_events(_commitment_events(store, run_id), int(run["n_robots"]), t,
                              initial_states(run))


# ---------------------------------------------------------------------- graphs
def contact_graph_from_frame(contacts: pd.DataFrame, n_robots: int, t_from: float | None,
                             t_to: float | None, states: dict[int, str]) -> nx.Graph:
    """Aggregated contact graph of contact intervals clipped to the window [t_from, t_to].

    An interval counts in ``contacts`` if it shares at least one instant with the window
    (closed intervals); its ``weight`` share is the length of that overlap. ``None`` leaves
    that side of the window open.
    """
    G = _robot_nodes(nx.Graph(), n_robots, states)
    if contacts.empty:
        return G
    lo = -math.inf if t_from is None else t_from
    hi = math.inf if t_to is None else t_to
    start = np.maximum(contacts.t_start.to_numpy(dtype=float), lo)
    end = np.minimum(contacts.t_end.to_numpy(dtype=float), hi)
    keep = start <= end
    i = contacts.robot_i.to_numpy()[keep]
    j = contacts.robot_j.to_numpy()[keep]
    clipped = pd.DataFrame({"u": np.minimum(i, j), "v": np.maximum(i, j),
                            "length": (end - start)[keep]})
    for (u, v), length, count in _sum_and_count(clipped, ["u", "v"], "length"):
        G.add_edge(u, v, weight=length, contacts=count)
    return G


def contact_graph(store: Store, run_id: str, t_from: float | None = None,
                  t_to: float | None = None) -> nx.Graph:
    """Contact graph of a run or a window: weight = time in contact, node ``state`` at the end.

    The states are those at ``t_to``, or at the run's ``t_end`` for an open window.
    """
    run = _run_row(store, run_id)
    states = _states_at_window_end(store, run, t_to)
    return contact_graph_from_frame(_contacts(store, run_id), int(run["n_robots"]), t_from,
                                    t_to, states)


def game_graph_from_frame(games: pd.DataFrame, n_robots: int, t_from: float | None,
                          t_to: float | None, states: dict[int, str]) -> nx.DiGraph:
    """Speaker -> hearer graph of the games played in [t_from, t_to] (``None``: open side)."""
    G = _robot_nodes(nx.DiGraph(), n_robots, states)
    if games.empty:
        return G
    lo = -math.inf if t_from is None else t_from
    hi = math.inf if t_to is None else t_to
    played = games[(games.t >= lo) & (games.t <= hi)]
    frame = pd.DataFrame({"u": played.speaker.to_numpy(), "v": played.hearer.to_numpy(),
                          "success": (played.outcome == "success").to_numpy(dtype=int)})
    for (u, v), successes, count in _sum_and_count(frame, ["u", "v"], "success"):
        G.add_edge(u, v, weight=count, successes=int(successes), failures=count - int(successes))
    return G


def game_graph(store: Store, run_id: str, t_from: float | None = None,
               t_to: float | None = None) -> nx.DiGraph:
    """Who spoke to whom: weight = number of games, with ``successes`` and ``failures``.

    Node ``state`` is the commitment at ``t_to``, or at the run's ``t_end``.
    """
    run = _run_row(store, run_id)
    states = _states_at_window_end(store, run, t_to)
    return game_graph_from_frame(_games(store, run_id), int(run["n_robots"]), t_from, t_to,
                                 states)


def undirected_weighted(D: nx.DiGraph, weight: str = "weight") -> nx.Graph:
    """The undirected graph of ``D`` with the weights of u -> v and v -> u summed.

    ``DiGraph.to_undirected`` keeps one of the two edges' data instead of adding them.
    """
    G = nx.Graph()
    G.add_nodes_from(D.nodes(data=True))
    for u, v, w in D.edges(data=weight, default=1):
        if G.has_edge(u, v):
            G[u][v][weight] += w
        else:
            G.add_edge(u, v, **{weight: w})
    return G


def spreading_tree_from_games(games: pd.DataFrame, creator: int,
                              t_created: float) -> nx.DiGraph:
    """Spreading tree of one word from the games played with it (columns t, speaker,
    hearer, outcome).

    Every robot but the creator is attached to the speaker of its first failed game with
    the word (the game in which it added the word); later receptions, and successes
    (the hearer knew the word already), add nothing.
    """
    T = nx.DiGraph()
    T.add_node(int(creator), t=float(t_created))
    if not games.empty:
        added = games[(games.outcome == "failure") & (games.t >= t_created)
                      & (games.hearer != creator)].sort_values("t", kind="stable")
        first = added.drop_duplicates("hearer", keep="first")
        for t, speaker, hearer in zip(first.t, first.speaker, first.hearer, strict=True):
            T.add_node(int(hearer), t=float(t))
            T.add_edge(int(speaker), int(hearer), t=float(t))
    _set_depths(T, int(creator))
    return T


def spreading_tree(store: Store, run_id: str, word: int) -> nx.DiGraph:
    """Who first received ``word`` from whom: root = its creator, node ``t`` and ``depth``."""
    created = store.query("SELECT creator, t_created FROM words WHERE run_id = ? AND word = ?",
                          [run_id, int(word)])
    if created.empty:
        raise KeyError(f"run {run_id}: no word {word}")
    games = store.query("SELECT t, speaker, hearer, outcome FROM games "
                        "WHERE run_id = ? AND word = ?", [run_id, int(word)])
    return spreading_tree_from_games(games, int(created.creator.iloc[0]),
                                     float(created.t_created.iloc[0]))


# ---------------------------------------------------------------------- measures
def modularity_by_state(G: nx.Graph, weight: str = "weight") -> float:
    """Modularity of the partition of the robots by commitment (node ``state``).

    High when the swarm talks within its foraging groups; nan without edge weight.
    """
    if G.size(weight=weight) == 0:
        return math.nan
    groups: dict[object, set] = defaultdict(set)
    for node, state in G.nodes(data="state"):
        groups[state].add(node)
    return float(modularity(G, list(groups.values()), weight=weight))


def state_mixing(G: nx.Graph, weight: str = "weight") -> tuple[list[str], np.ndarray]:
    """The states and the normalised weighted mixing matrix e (e[s, r]: share of edge
    weight from state s to state r; symmetric for an undirected graph)."""
    states = sorted({s for _, s in G.nodes(data="state")}, key=str)
    index = {s: k for k, s in enumerate(states)}
    e = np.zeros((len(states), len(states)))
    for u, v, w in G.edges(data=weight, default=1):
        a, b = index[G.nodes[u].get("state")], index[G.nodes[v].get("state")]
        e[a, b] += w
        if not G.is_directed():
            e[b, a] += w
    total = e.sum()
    return states, (e / total if total > 0 else e)


def state_assortativity(G: nx.Graph, weight: str = "weight") -> float:
    """Newman's weighted attribute assortativity r of the node ``state``.

    r = (sum_i e_ii - sum_i a_i b_i) / (1 - sum_i a_i b_i); nan without edge weight or
    when every edge weight sits on nodes of a single state (denominator 0).
    """
    _, e = state_mixing(G, weight)
    if e.sum() == 0:
        return math.nan
    expected = float(e.sum(axis=1) @ e.sum(axis=0))
    denominator = 1.0 - expected
    if abs(denominator) < 1e-12:
        return math.nan
    return float((np.trace(e) - expected) / denominator)


def between_share(G: nx.Graph, weight: str = "weight") -> float:
    """Share of the weight between committed robots that joins an A robot to a B robot.

    nan when no edge (or no weight) joins two committed robots.
    """
    total = between = 0.0
    for u, v, w in G.edges(data=weight, default=1):
        su, sv = G.nodes[u].get("state"), G.nodes[v].get("state")
        if su in COMMITTED and sv in COMMITTED:
            total += w
            if su != sv:
                between += w
    return between / total if total > 0 else math.nan


def earliest_arrival(contacts: pd.DataFrame, source: int, t0: float,
                     n_robots: int | None = None) -> dict[int, float]:
    """Earliest time-respecting arrival at every robot of information leaving ``source`` at t0.

    Information crosses a contact [ts, te] from u to v if u has it by te, and reaches v at
    max(ts, arrival(u)). Arrival times only grow along a time-respecting path, so a
    Dijkstra-style label setting is exact. Robots are 0..n_robots-1 (default: those of the
    contacts and the source); unreached robots get inf.
    """
    robots = (set(range(n_robots)) if n_robots is not None else
              set(contacts.robot_i.astype(int)) | set(contacts.robot_j.astype(int)))
    arrival = dict.fromkeys(robots | {int(source)}, math.inf)
    links: dict[int, list[tuple[float, float, int]]] = defaultdict(list)
    for i, j, ts, te in zip(contacts.robot_i, contacts.robot_j, contacts.t_start,
                            contacts.t_end, strict=True):
        links[int(i)].append((float(ts), float(te), int(j)))
        links[int(j)].append((float(ts), float(te), int(i)))
    arrival[int(source)] = float(t0)
    queue = [(float(t0), int(source))]
    done: set[int] = set()
    while queue:
        t_u, u = heapq.heappop(queue)
        if u in done:
            continue
        done.add(u)
        for ts, te, v in links[u]:
            if te >= t_u and v not in done:
                t_v = max(ts, t_u)
                if t_v < arrival.get(v, math.inf):
                    arrival[v] = t_v
                    heapq.heappush(queue, (t_v, v))
    return arrival


def reachability(arrivals: dict[int, float], t: float) -> float:
    """Fraction of the robots other than the source reached by time ``t``.

    The source is the one robot arrived at t0 by definition, so it is discounted as one of
    the robots with an arrival <= t (none before t0); nan for a lone robot.
    """
    if len(arrivals) < 2:
        return math.nan
    reached = sum(1 for a in arrivals.values() if a <= t)
    return max(reached - 1, 0) / (len(arrivals) - 1)


def tree_depth(T: nx.DiGraph) -> int:
    """Largest node ``depth`` of a spreading tree (0 for the creator alone)."""
    return max(_depth_levels(T), default=0)


def tree_breadth(T: nx.DiGraph) -> int:
    """Largest number of nodes at one depth level of a spreading tree."""
    return max(_depth_levels(T).values(), default=0)


def tree_size(T: nx.DiGraph) -> int:
    """Number of robots in a spreading tree, the creator included."""
    return T.number_of_nodes()


# ---------------------------------------------------------------------- per run
def run_topology(store: Store, run_id: str) -> dict:
    """Network measures of one run: contact and game graphs, the final word's spreading.

    Contact measures are nan when the run recorded no contacts; tree measures and
    reachability are None when the run did not converge (no final word).
    """
    run = _run_row(store, run_id)
    n_robots = int(run["n_robots"])
    events = _commitment_events(store, run_id)
    states = states_from_events(events, n_robots, _end_time(run), initial_states(run))
    contacts = _contacts(store, run_id)
    out = {key: _plain(run.get(key)) for key in
           ("run_id", "class", "t_conv", "converged", "game", "p_sigma", "p_s", "seed")}
    contact = contact_graph_from_frame(contacts, n_robots, None, None, states)
    out.update(_split_measures(contact, "") if not contacts.empty else
               dict.fromkeys(("modularity", "assortativity", "between_share"), math.nan))
    games = game_graph_from_frame(_games(store, run_id), n_robots, None, None, states)
    out.update(_split_measures(undirected_weighted(games), "game_"))
    out.update(dict.fromkeys(("tree_depth", "tree_breadth", "tree_size", "reachability")))
    w_f = _plain(run.get("w_f"))
    if _plain(run.get("converged")) and w_f is not None:
        T = spreading_tree(store, run_id, int(w_f))
        out.update(tree_depth=tree_depth(T), tree_breadth=tree_breadth(T), tree_size=tree_size(T))
        root = next(n for n, d in T.nodes(data="depth") if d == 0)
        if contacts.empty:
            out["reachability"] = math.nan
        else:
            arrivals = earliest_arrival(contacts, root, T.nodes[root]["t"], n_robots)
            out["reachability"] = reachability(arrivals, float(run["t_conv"]))
    return out


def topology_table(store: Store, where: str = "status = 'ok'") -> pd.DataFrame:
    """``run_topology`` of every run matching the SQL condition ``where``, one row each."""
    run_ids = store.query(f"SELECT run_id FROM runs WHERE {where} ORDER BY run_id").run_id
    return pd.DataFrame([run_topology(store, run_id) for run_id in run_ids])


# ---------------------------------------------------------------------- helpers
def _split_measures(G: nx.Graph, prefix: str) -> dict[str, float]:
    return {f"{prefix}modularity": modularity_by_state(G),
            f"{prefix}assortativity": state_assortativity(G),
            f"{prefix}between_share": between_share(G)}


def _robot_nodes(G: nx.Graph, n_robots: int, states: dict[int, str]) -> nx.Graph:
    G.add_nodes_from((r, {"state": states.get(r, UNCOMMITTED)}) for r in range(n_robots))
    return G


def _sum_and_count(frame: pd.DataFrame, keys: list[str], column: str):
    """(key tuple as ints, sum of column, row count) per group."""
    grouped = frame.groupby(keys, sort=True)[column].agg(["sum", "size"])
    for key, total, count in zip(grouped.index, grouped["sum"], grouped["size"], strict=True):
        yield tuple(int(k) for k in key), float(total), int(count)


def _set_depths(T: nx.DiGraph, root: int) -> None:
    """Node ``depth`` = hops from the root; None for a node the root does not reach (only
    an inconsistent games log, where a speaker had not received the word, gives one)."""
    nx.set_node_attributes(T, None, "depth")
    nx.set_node_attributes(T, nx.single_source_shortest_path_length(T, root), "depth")


def _depth_levels(T: nx.DiGraph) -> Counter:
    return Counter(d for _, d in T.nodes(data="depth") if d is not None)


def _plain(value):
    """A pandas/numpy scalar as a plain Python value, missing values as None."""
    if value is None or (not isinstance(value, str) and pd.isna(value)):
        return None
    return value.item() if hasattr(value, "item") else value


def _run_row(store: Store, run_id: str) -> dict:
    rows = store.query("SELECT * FROM runs WHERE run_id = ?", [run_id])
    if rows.empty:
        raise KeyError(f"no run {run_id}")
    return rows.iloc[0].to_dict()


def _end_time(run: dict) -> float:
    t_end = _plain(run.get("t_end"))
    return math.inf if t_end is None else float(t_end)


def _states_at_window_end(store: Store, run: dict, t_to: float | None) -> dict[int, str]:
    t = _end_time(run) if t_to is None else t_to
    return states_from_events(_commitment_events(store, run["run_id"]), int(run["n_robots"]), t,
                              initial_states(run))


def _commitment_events(store: Store, run_id: str) -> pd.DataFrame:
    return store.query("SELECT t, robot, old_state, new_state FROM commitment_events "
                       "WHERE run_id = ?", [run_id])


def _contacts(store: Store, run_id: str) -> pd.DataFrame:
    return store.query("SELECT robot_i, robot_j, t_start, t_end FROM contacts "
                       "WHERE run_id = ?", [run_id])


def _games(store: Store, run_id: str) -> pd.DataFrame:
    return store.query("SELECT t, speaker, hearer, word, outcome FROM games "
                       "WHERE run_id = ?", [run_id])
