"""Interaction networks (analysis/networks.py): exact answers on hand-made contact logs,
game logs and graphs, and one synthetic run read back from a DuckDB store."""

from __future__ import annotations

import math

import networkx as nx
import pandas as pd
import pyarrow as pa
import pytest

from abm.store import Store
from analysis.networks import (
    between_share,
    contact_graph,
    contact_graph_from_frame,
    earliest_arrival,
    game_graph,
    game_graph_from_frame,
    modularity_by_state,
    reachability,
    run_topology,
    spreading_tree,
    spreading_tree_from_games,
    state_assortativity,
    states_at,
    states_from_events,
    topology_table,
    tree_breadth,
    tree_depth,
    tree_size,
    undirected_weighted,
)

INF = math.inf


def contact_log(rows: list[tuple[int, int, float, float]]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=["robot_i", "robot_j", "t_start", "t_end"])


def game_log(rows: list[tuple[float, int, int, str]]) -> pd.DataFrame:
    return pd.DataFrame(rows, columns=["t", "speaker", "hearer", "outcome"])


def graph(states: dict[int, str], edges: list[tuple[int, int, float]]) -> nx.Graph:
    G = nx.Graph()
    G.add_nodes_from((n, {"state": s}) for n, s in states.items())
    G.add_weighted_edges_from(edges)
    return G


# ---------------------------------------------------------------------- earliest arrival
CHAIN = contact_log([(0, 1, 0, 10), (1, 2, 20, 30), (2, 3, 5, 8)])


def test_information_cannot_use_a_contact_that_is_over():
    assert earliest_arrival(CHAIN, 0, 0.0) == {0: 0, 1: 0, 2: 20, 3: INF}


def test_reversed_timing_makes_the_end_of_the_chain_reachable():
    contacts = contact_log([(0, 1, 5, 8), (1, 2, 0, 10), (2, 3, 20, 30)])
    assert earliest_arrival(contacts, 0, 0.0) == {0: 0, 1: 5, 2: 5, 3: 20}


def test_the_chain_read_from_its_other_end():
    assert earliest_arrival(CHAIN, 3, 0.0) == {0: INF, 1: 20, 2: 5, 3: 0}


def test_arrival_inside_a_running_contact_is_the_arrival_time():
    assert earliest_arrival(CHAIN, 0, 3.0) == {0: 3, 1: 3, 2: 20, 3: INF}
    assert earliest_arrival(CHAIN, 0, 11.0) == {0: 11, 1: INF, 2: INF, 3: INF}


def test_an_indirect_path_beats_a_later_direct_contact():
    contacts = contact_log([(0, 2, 50, 60), (0, 1, 0, 1), (1, 2, 10, 11)])
    assert earliest_arrival(contacts, 0, 0.0) == {0: 0, 1: 0, 2: 10}


def test_robots_without_contacts_are_unreached():
    assert earliest_arrival(CHAIN, 0, 0.0, n_robots=6) == {0: 0, 1: 0, 2: 20, 3: INF,
                                                           4: INF, 5: INF}


def test_reachability_counts_the_robots_other_than_the_source():
    arrivals = earliest_arrival(CHAIN, 0, 0.0)
    assert reachability(arrivals, 19.0) == pytest.approx(1 / 3)
    assert reachability(arrivals, 20.0) == pytest.approx(2 / 3)
    assert reachability(arrivals, 1e9) == pytest.approx(2 / 3)
    assert reachability({0: 0.0, 1: 0.0}, 0.0) == 1.0
    assert math.isnan(reachability({0: 0.0}, 5.0))


# ---------------------------------------------------------------------- spreading trees
def test_a_star_has_depth_one_and_breadth_five():
    games = game_log([(float(k), 0, k, "failure") for k in range(1, 6)])
    T = spreading_tree_from_games(games, 0, 0.0)
    assert (tree_depth(T), tree_breadth(T), tree_size(T)) == (1, 5, 6)
    assert set(T.edges) == {(0, k) for k in range(1, 6)}


def test_only_the_first_reception_counts_and_a_success_adds_no_edge():
    games = game_log([
        (8.0, 0, 2, "failure"),   # 2 receives the word again: no second edge
        (2.0, 0, 1, "failure"),
        (3.0, 0, 5, "success"),   # a success never adds an edge (5 stays out)
        (4.0, 1, 0, "success"),
        (5.0, 1, 2, "failure"),
        (6.0, 2, 1, "success"),
        (7.0, 2, 3, "failure"),
        (9.0, 1, 4, "failure"),
        (10.0, 3, 0, "failure"),  # the creator getting its word back is not a reception
    ])
    T = spreading_tree_from_games(games, 0, 1.0)
    assert set(T.edges) == {(0, 1), (1, 2), (2, 3), (1, 4)}
    assert dict(T.nodes(data="depth")) == {0: 0, 1: 1, 2: 2, 3: 3, 4: 2}
    assert dict(T.nodes(data="t")) == {0: 1.0, 1: 2.0, 2: 5.0, 3: 7.0, 4: 9.0}
    assert T.edges[1, 2]["t"] == 5.0
    assert (tree_depth(T), tree_breadth(T), tree_size(T)) == (3, 2, 5)


def test_a_word_nobody_received_is_its_creator_alone():
    T = spreading_tree_from_games(game_log([]), 7, 3.0)
    assert dict(T.nodes(data=True)) == {7: {"t": 3.0, "depth": 0}}
    assert (tree_depth(T), tree_breadth(T), tree_size(T)) == (0, 1, 1)


# ---------------------------------------------------------------------- split measures
BRIDGE = 0.5
TWO_GROUPS = graph({0: "A", 1: "A", 2: "A", 3: "B", 4: "B", 5: "B"},
                   [(0, 1, 1), (0, 2, 1), (1, 2, 1), (3, 4, 1), (3, 5, 1), (4, 5, 1),
                    (2, 3, BRIDGE)])


def test_modularity_of_two_communities_joined_by_a_light_bridge():
    m = 6 + BRIDGE                 # total edge weight
    inside, degrees = 3, 6 + BRIDGE  # per community: internal weight, sum of degrees
    expected = 2 * (inside / m - (degrees / (2 * m)) ** 2)
    assert modularity_by_state(TWO_GROUPS) == pytest.approx(expected, abs=1e-12)
    assert expected == pytest.approx(6 / 6.5 - 0.5)


def test_assortativity_of_two_communities_is_close_to_but_below_one():
    m = 6 + BRIDGE
    e_same, ab = 6 / m, 0.5  # sum_i e_ii; sum_i a_i b_i with a = b = (1/2, 1/2)
    expected = (e_same - ab) / (1 - ab)
    r = state_assortativity(TWO_GROUPS)
    assert r == pytest.approx(expected, abs=1e-12)
    assert 0.8 < r < 1


def test_between_share_is_the_bridge_over_all_committed_weight():
    assert between_share(TWO_GROUPS) == pytest.approx(BRIDGE / (6 + BRIDGE), abs=1e-15)


def test_between_share_ignores_uncommitted_robots():
    G = graph({0: "A", 1: "B", 2: "U", 3: "A"}, [(0, 1, 2), (1, 2, 50), (0, 2, 7), (0, 3, 6)])
    assert between_share(G) == pytest.approx(2 / 8)
    assert math.isnan(between_share(graph({0: "A", 1: "U"}, [(0, 1, 3)])))


def test_a_perfectly_disassortative_bipartite_graph_has_assortativity_minus_one():
    G = graph({0: "A", 1: "A", 2: "B", 3: "B", 4: "B"},
              [(0, 2, 1), (0, 3, 2.5), (0, 4, 4), (1, 2, 0.3), (1, 4, 7)])
    assert state_assortativity(G) == pytest.approx(-1.0, abs=1e-12)
    assert between_share(G) == 1.0


def test_unit_weight_assortativity_agrees_with_networkx():
    G = nx.les_miserables_graph()
    nx.set_edge_attributes(G, 1, "weight")
    for k, node in enumerate(sorted(G)):
        G.nodes[node]["state"] = "UAB"[(k * 7) % 3] if k % 5 else "A"
    expected = nx.attribute_assortativity_coefficient(G, "state")
    assert state_assortativity(G) == pytest.approx(expected, abs=1e-12)


def test_measures_are_nan_where_undefined():
    empty = graph({0: "A", 1: "B"}, [])
    single_state = graph({0: "A", 1: "A", 2: "A"}, [(0, 1, 1), (1, 2, 2)])
    assert math.isnan(modularity_by_state(empty))
    assert math.isnan(state_assortativity(empty))
    assert math.isnan(between_share(empty))
    assert math.isnan(state_assortativity(single_state))
    assert between_share(single_state) == 0.0


def test_modularity_ignores_isolated_robots():
    G = TWO_GROUPS.copy()
    G.add_node(6, state="U")
    assert modularity_by_state(G) == pytest.approx(modularity_by_state(TWO_GROUPS))


# ---------------------------------------------------------------------- graphs from frames
def test_contact_intervals_are_clipped_to_the_window():
    contacts = contact_log([(0, 1, 0, 10), (0, 1, 15, 25), (1, 2, 18, 40), (0, 2, 30, 35),
                            (1, 3, 20, 22)])
    states = {0: "A", 1: "B", 2: "U"}
    G = contact_graph_from_frame(contacts, 4, 5.0, 20.0, states)
    assert sorted(G.nodes) == [0, 1, 2, 3]
    assert dict(G.nodes(data="state")) == {0: "A", 1: "B", 2: "U", 3: "U"}
    assert {(u, v): (d["weight"], d["contacts"]) for u, v, d in G.edges(data=True)} == {
        (0, 1): (10.0, 2),  # [5, 10] and [15, 20]
        (1, 2): (2.0, 1),   # [18, 20]
        (1, 3): (0.0, 1),   # touches the window's end only
    }
    whole = contact_graph_from_frame(contacts, 4, None, None, states)
    assert whole[0][1] == {"weight": 20.0, "contacts": 2}
    assert whole[0][2] == {"weight": 5.0, "contacts": 1}
    assert contact_graph_from_frame(contacts, 4, 26.0, None, states)[1][2]["weight"] == 14.0


def test_game_graph_counts_successes_and_failures_per_direction():
    games = game_log([(1.0, 0, 1, "success"), (2.0, 0, 1, "failure"), (3.0, 1, 0, "failure"),
                      (4.0, 0, 1, "success"), (9.0, 2, 1, "success")])
    D = game_graph_from_frame(games, 3, None, None, {})
    assert D[0][1] == {"weight": 3, "successes": 2, "failures": 1}
    assert D[1][0] == {"weight": 1, "successes": 0, "failures": 1}
    assert D[2][1] == {"weight": 1, "successes": 1, "failures": 0}
    window = game_graph_from_frame(games, 3, 2.0, 4.0, {})
    assert sorted(window.edges) == [(0, 1), (1, 0)]
    assert window[0][1]["weight"] == 2
    G = undirected_weighted(D)
    assert {(u, v): w for u, v, w in G.edges(data="weight")} == {(0, 1): 4, (1, 2): 1}


def test_states_count_events_up_to_and_including_the_instant():
    events = pd.DataFrame({"t": [10.0, 5.0, 20.0], "robot": [0, 0, 1],
                           "new_state": ["U", "A", "B"]})
    assert states_from_events(events, 3, 4.9) == {0: "U", 1: "U", 2: "U"}
    assert states_from_events(events, 3, 5.0) == {0: "A", 1: "U", 2: "U"}
    assert states_from_events(events, 3, 20.0) == {0: "U", 1: "B", 2: "U"}


# ---------------------------------------------------------------------- from the store
COMMITMENTS = [(10, 0, "U", "A"), (12, 1, "U", "A"), (15, 2, "U", "B"), (20, 3, "U", "B"),
               (80, 3, "B", "U"), (90, 3, "U", "A")]
CONTACTS = [(0, 1, 0, 30), (1, 2, 40, 50), (2, 3, 30, 38), (2, 3, 55, 60), (0, 3, 96, 99)]
WORD, OTHER_WORD = 7, 8
GAMES = [(6, 0, 1, WORD, "failure"), (42, 1, 2, WORD, "failure"), (55, 2, 3, WORD, "failure"),
         (57, 3, 2, OTHER_WORD, "failure"), (58, 3, 2, WORD, "success"),
         (60, 1, 2, WORD, "success"), (70, 3, 4, WORD, "failure")]
COMMIT_SCHEMA = pa.schema([("run_id", pa.string()), ("t", pa.float64()), ("robot", pa.int32()),
                           ("old_state", pa.string()), ("new_state", pa.string()),
                           ("cause", pa.string()), ("partner", pa.int32())])


def run_row(run_id: str, seed: int, status: str = "ok", **extra) -> dict:
    return {"run_id": run_id, "experiment": "synthetic", "seed": seed, "status": status,
            "n_robots": 5, "game": "classic", "p_sigma": 0.7, "p_s": 0.001, "t_end": 100.0,
            "converged": False, "t_conv": None, "w_f": None, "class": None, **extra}


def synthetic_run(run_id: str) -> dict[str, pa.Table]:
    """Five robots; robot 3 switches B -> U -> A; word 7 spreads 0 -> 1 -> 2 -> 3 -> 4."""
    return {
        "runs": pa.Table.from_pylist([run_row(run_id, 0, converged=True, t_conv=95.0,
                                              w_f=WORD, **{"class": "OO"})]),
        "commitment_events": pa.Table.from_pylist([
            {"run_id": run_id, "t": float(t), "robot": r, "old_state": o, "new_state": n,
             "cause": "discovery", "partner": None} for t, r, o, n in COMMITMENTS],
            schema=COMMIT_SCHEMA),
        "contacts": pa.Table.from_pylist([
            {"run_id": run_id, "robot_i": i, "robot_j": j, "t_start": float(a),
             "t_end": float(b), "state_i": "U", "state_j": "U", "in_nest_i": False,
             "in_nest_j": False} for i, j, a, b in CONTACTS]),
        "games": pa.Table.from_pylist([
            {"run_id": run_id, "t": float(t), "speaker": s, "hearer": h, "word": w,
             "outcome": o, "speaker_state": "U", "hearer_state": "U", "speaker_in_nest": False,
             "hearer_in_nest": False, "speaker_x": 0.0, "speaker_y": 0.0, "hearer_x": 0.0,
             "hearer_y": 0.0} for t, s, h, w, o in GAMES]),
        "words": pa.Table.from_pylist([
            {"run_id": run_id, "word": w, "t_created": t, "creator": c, "source": "A",
             "creator_state": "U", "how": "speaking", "tiebreak": 0.5}
            for w, t, c in [(WORD, 5.0, 0), (OTHER_WORD, 21.0, 3)]]),
    }


@pytest.fixture
def store(tmp_path):
    path = tmp_path / "networks.duckdb"
    with Store(path) as writer:
        writer.write_run(synthetic_run("r1"))
        writer.write_run({"runs": pa.Table.from_pylist([run_row("r2", 1)])})
        writer.write_run({"runs": pa.Table.from_pylist([run_row("r3", 2, status="failed")])})
    with Store(path, read_only=True) as reader:
        yield reader


def test_states_at_read_from_the_store(store):
    assert states_at(store, "r1", 50.0) == {0: "A", 1: "A", 2: "B", 3: "B", 4: "U"}
    assert states_at(store, "r1", 85.0) == {0: "A", 1: "A", 2: "B", 3: "U", 4: "U"}


def test_contact_graph_of_a_stored_run(store):
    G = contact_graph(store, "r1")
    assert dict(G.nodes(data="state")) == {0: "A", 1: "A", 2: "B", 3: "A", 4: "U"}
    assert {(u, v): (d["weight"], d["contacts"]) for u, v, d in G.edges(data=True)} == {
        (0, 1): (30.0, 1), (1, 2): (10.0, 1), (2, 3): (13.0, 2), (0, 3): (3.0, 1)}
    W = contact_graph(store, "r1", 20.0, 45.0)
    assert dict(W.nodes(data="state")) == {0: "A", 1: "A", 2: "B", 3: "B", 4: "U"}
    assert {(u, v): w for u, v, w in W.edges(data="weight")} == {
        (0, 1): 10.0, (1, 2): 5.0, (2, 3): 8.0}


def test_game_graph_and_spreading_trees_of_a_stored_run(store):
    D = game_graph(store, "r1")
    assert {(u, v): (d["weight"], d["successes"], d["failures"])
            for u, v, d in D.edges(data=True)} == {
        (0, 1): (1, 0, 1), (1, 2): (2, 1, 1), (2, 3): (1, 0, 1), (3, 2): (2, 1, 1),
        (3, 4): (1, 0, 1)}
    W = game_graph(store, "r1", 50.0, 60.0)
    assert {(u, v): d["weight"] for u, v, d in W.edges(data=True)} == {
        (2, 3): 1, (3, 2): 2, (1, 2): 1}
    T = spreading_tree(store, "r1", WORD)
    assert set(T.edges) == {(0, 1), (1, 2), (2, 3), (3, 4)}
    assert dict(T.nodes(data="depth")) == {0: 0, 1: 1, 2: 2, 3: 3, 4: 4}
    assert T.nodes[0]["t"] == 5.0
    other = spreading_tree(store, "r1", OTHER_WORD)
    assert set(other.edges) == {(3, 2)} and other.nodes[3]["t"] == 21.0


def expected_contact_measures() -> dict[str, float]:
    """By hand: edges AA 30, AB 10, BA 13, AA 3 (m = 56); A = {0, 1, 3}, B = {2}, U = {4}."""
    m = 56
    a_A, a_B = 89 / (2 * m), 23 / (2 * m)  # degree shares of A and B
    ab = a_A**2 + a_B**2
    return {"modularity": 33 / m - a_A**2 - a_B**2,
            "assortativity": (66 / (2 * m) - ab) / (1 - ab),
            "between_share": 23 / 56}


def expected_game_measures() -> dict[str, float]:
    """By hand: undirected 0-1 (AA) 1, 1-2 (AB) 2, 2-3 (BA) 3, 3-4 (AU) 1; m = 7."""
    a_A, a_B, a_U = 8 / 14, 5 / 14, 1 / 14
    ab = a_A**2 + a_B**2 + a_U**2
    return {"game_modularity": 1 / 7 - ab,
            "game_assortativity": (2 / 14 - ab) / (1 - ab),
            "game_between_share": 5 / 6}


def test_run_topology_of_a_converged_run(store):
    got = run_topology(store, "r1")
    assert {k: got[k] for k in ("run_id", "class", "t_conv", "converged", "game", "p_sigma",
                                "p_s", "seed")} == {
        "run_id": "r1", "class": "OO", "t_conv": 95.0, "converged": True, "game": "classic",
        "p_sigma": 0.7, "p_s": 0.001, "seed": 0}
    for key, value in {**expected_contact_measures(), **expected_game_measures()}.items():
        assert got[key] == pytest.approx(value, abs=1e-12), key
    assert (got["tree_depth"], got["tree_breadth"], got["tree_size"]) == (4, 1, 5)
    # from robot 0 at t = 5: 1 at 5, 2 at 40, 3 at 55 (the 2-3 contact at 30-38 is too
    # early); robot 4 never meets anyone
    assert got["reachability"] == pytest.approx(3 / 4)


def test_run_topology_of_a_run_without_contacts_or_games(store):
    got = run_topology(store, "r2")
    for key in ("modularity", "assortativity", "between_share", "game_modularity",
                "game_assortativity", "game_between_share"):
        assert math.isnan(got[key]), key
    for key in ("tree_depth", "tree_breadth", "tree_size", "reachability", "class", "t_conv"):
        assert got[key] is None, key
    assert got["converged"] is False


def test_topology_table_has_one_row_per_matching_run(store):
    table = topology_table(store)
    assert list(table.run_id) == ["r1", "r2"]
    assert table.set_index("run_id").loc["r1", "modularity"] == pytest.approx(
        expected_contact_measures()["modularity"])
    assert table.groupby("class").tree_depth.mean().to_dict() == {"OO": 4.0}
    assert list(topology_table(store, "status = 'failed'").run_id) == ["r3"]
    assert topology_table(store, "seed > 10").empty
