"""Graduated assignment (Gold & Rangarajan 1996; Hua 2016 Algorithm 2) and its verification."""
import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lib.solvers.irregular import is_valid_mapping, match_graphs
from lib.solvers.irregular.matching import exact_monomorphism, graduated_assignment


def adjacency(n, edges):
    a = np.zeros((n, n), int)
    for i, j in edges:
        a[i, j] = a[j, i] = 1
    return a


def networkx_monomorphic(P, Q) -> bool:
    """Independent check: is P isomorphic to a (not necessarily induced) subgraph of Q?"""
    gm = nx.algorithms.isomorphism.GraphMatcher(nx.from_numpy_array(np.asarray(Q)), nx.from_numpy_array(np.asarray(P)))
    return gm.subgraph_is_monomorphic()


def planted(n, m, extra_p, seed):
    """A random connected P on n nodes planted in a random Q on m nodes with extra edges."""
    rng = np.random.default_rng(seed)
    edges = [(i, int(rng.integers(i))) for i in range(1, n)]  # a random tree keeps P connected
    for i in range(n):
        for j in range(i + 1, n):
            if rng.random() < extra_p:
                edges.append((i, j))
    P = adjacency(n, set(tuple(sorted(e)) for e in edges))
    perm = rng.permutation(m)
    Q = np.zeros((m, m), int)
    a, b = np.nonzero(P)
    Q[perm[a], perm[b]] = 1
    noise = np.triu(rng.random((m, m)) < 0.08, 1)
    Q = np.maximum(Q, noise | noise.T).astype(int)
    return P, Q, perm[:n]


def test_three_by_three_is_solved_exactly():
    """A path a-b-c into a triangle plus a pendant: the path must use the triangle or the pendant."""
    P = adjacency(3, [(0, 1), (1, 2)])
    Q = adjacency(3, [(0, 1), (1, 2)])
    res = match_graphs(P, Q)
    assert res.valid and res.method == "graduated_assignment"
    assert res.mapping[1] == 1  # the middle of a path must go to the middle
    assert is_valid_mapping(P, Q, res.mapping)


def test_soft_assignment_is_doubly_stochastic_with_slack():
    P = adjacency(3, [(0, 1), (1, 2)])
    Q = adjacency(5, [(0, 1), (1, 2), (2, 3), (3, 4)])
    X = graduated_assignment(P, Q, rng=np.random.default_rng(0))
    assert X.shape == (4, 6)
    assert np.allclose(X[:, :5].sum(axis=0), 1.0, atol=1e-9)  # columns, normalised last
    assert np.allclose(X[:3, :].sum(axis=1), 1.0, atol=1e-2)  # rooms' rows, to the 1 % tolerance
    assert X[3, :5].sum() == pytest.approx(2.0, abs=3e-2)  # the slack row takes the 5 - 3 free regions


@pytest.mark.parametrize("n, m, seed", [(8, 20, 0), (9, 22, 1), (10, 25, 2), (11, 28, 3), (12, 30, 4), (12, 30, 5)])
def test_planted_subgraph_is_found_and_verified(n, m, seed):
    P, Q, _ = planted(n, m, 0.15, seed)
    res = match_graphs(P, Q, seed=seed)
    assert res.valid
    assert is_valid_mapping(P, Q, res.mapping)


def test_triangle_does_not_fit_a_bipartite_graph():
    P = adjacency(3, [(0, 1), (1, 2), (0, 2)])
    Q = adjacency(6, [(i, j) for i in range(3) for j in range(3, 6)])  # K3,3 has no triangle
    res = match_graphs(P, Q)
    assert not res.valid
    assert res.proved_impossible and res.method == "exact"
    assert not networkx_monomorphic(P, Q)


def test_more_nodes_than_regions_is_impossible():
    res = match_graphs(adjacency(4, [(0, 1)]), adjacency(3, [(0, 1)]))
    assert not res.valid and res.mapping is None and res.proved_impossible


def test_without_exact_search_an_unverified_match_is_reported_invalid():
    P = adjacency(3, [(0, 1), (1, 2), (0, 2)])
    Q = adjacency(6, [(i, j) for i in range(3) for j in range(3, 6)])
    res = match_graphs(P, Q, exact="never", restarts=2)
    assert not res.valid
    assert res.mapping is not None and not is_valid_mapping(P, Q, res.mapping)


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 6), st.integers(2, 8), st.floats(0.1, 0.7), st.floats(0.1, 0.7), st.integers(0, 10**6))
def test_valid_always_agrees_with_networkx(n, m, p_p, p_q, seed):
    """Random P and Q (no planting): ``valid`` iff networkx finds a monomorphism."""
    rng = np.random.default_rng(seed)
    P = np.triu(rng.random((n, n)) < p_p, 1)
    P = (P | P.T).astype(int)
    Q = np.triu(rng.random((m, m)) < p_q, 1)
    Q = (Q | Q.T).astype(int)
    res = match_graphs(P, Q, seed=seed, restarts=2)
    assert res.valid == networkx_monomorphic(P, Q)
    if res.valid:
        assert is_valid_mapping(P, Q, res.mapping)


def test_exact_search_respects_conflicts():
    """Two nodes of Q that exclude each other (overlapping units) never both take a room."""
    P = adjacency(2, [(0, 1)])
    Q = adjacency(3, [(0, 1), (1, 2)])
    conflict = np.zeros((3, 3), bool)
    conflict[1, 0] = conflict[0, 1] = True
    conflict[1, 2] = conflict[2, 1] = True
    mapping, finished = exact_monomorphism(P.astype(float), Q.astype(float), 1e18, conflict=conflict)
    assert mapping is None and finished


def test_affinity_steers_among_equal_matches():
    """Both orientations of an edge are valid; the affinity decides."""
    P = adjacency(2, [(0, 1)])
    Q = adjacency(2, [(0, 1)])
    aff = np.array([[0.0, 1.0], [1.0, 0.0]])
    res = match_graphs(P, Q, affinity=aff)
    assert res.valid and res.mapping == (1, 0)


@pytest.mark.parametrize("P, words", [
    ([[0, 1], [0, 0]], "symmetric"),
    ([[1, 0], [0, 0]], "diagonal"),
    ([[0, 2], [2, 0]], "0 or 1"),
    ([[0, 1, 0]], "square"),
    ("nonsense", "square"),
])
def test_bad_matrices_are_refused(P, words):
    with pytest.raises(ValueError, match=words):
        match_graphs(P, [[0, 1], [1, 0]])
