//! The explicit exploration of the abstract states: paths, cycles and moves confirming witnesses.

use super::Skeleton;
use crate::automaton::{Dwell, Mode};
use std::collections::{BTreeSet, HashMap, VecDeque};

/// A move of the abstract state graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum Move {
    /// A jump along an edge.
    Edge(u32),
    /// A flow step in the mode without a jump.
    Stay,
}

/// One abstract state: mode (node index), variables, edge budgets used.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct AbsState {
    pub(crate) node: usize,
    pub(crate) vals: Vec<f64>,
    pub(crate) used: Vec<u64>,
}

/// The explored abstract states.
pub(crate) struct Explored {
    pub(crate) states: Vec<AbsState>,
    pub(crate) parent: Vec<Option<(usize, Move)>>,
    pub(crate) succ: Vec<Vec<(usize, Move)>>,
    /// Jumps that leave the bounds: (state, edge, values after).
    pub(crate) out_of_bounds: Vec<(usize, u32, Vec<f64>)>,
    /// `false` when the state limit was hit or an initial range could not
    /// be enumerated.
    pub(crate) complete: bool,
}

fn key(s: &AbsState) -> (usize, Vec<u64>, Vec<u64>) {
    (
        s.node,
        s.vals.iter().map(|v| v.to_bits()).collect(),
        s.used.clone(),
    )
}

impl<Q: Mode, X> Skeleton<'_, Q, X> {
    /// Whether node `n` can stay at `v` for ever in the abstraction (no
    /// dwell bound that the checks accept).
    fn stays_unbounded(&self, n: usize, v: &[f64], bounded: &[bool]) -> bool {
        !bounded[n] && self.modes[n].stays.iter().any(|l| self.lits_hold(l, v))
    }

    /// Breadth-first exploration of the abstract states from the initial
    /// ones, up to `max_states`. `bounded[n]`: node `n`'s stays are bounded
    /// (a dwell budget or a proved measure), so they add no move.
    pub(crate) fn explore(&self, bounded: &[bool]) -> Explored {
        let aut = self.aut;
        let mut ex = Explored {
            states: Vec::new(),
            parent: Vec::new(),
            succ: Vec::new(),
            out_of_bounds: Vec::new(),
            complete: true,
        };
        let mut index: HashMap<(usize, Vec<u64>, Vec<u64>), usize> = HashMap::new();
        let mut queue = VecDeque::new();
        // Initial values: every integer point of the initial box (a real
        // range of positive width cannot be enumerated: its lower end only).
        let mut starts: Vec<Vec<f64>> = vec![Vec::new()];
        for (i, v) in aut.discrete.vars.iter().enumerate() {
            let [a, b] = v.init;
            let values: Vec<f64> = if a == b {
                vec![a]
            } else if self.ints[i] && (b - a) <= 1000.0 {
                (a as i64..=b as i64).map(|k| k as f64).collect()
            } else {
                ex.complete = false;
                vec![a]
            };
            starts = starts
                .iter()
                .flat_map(|s| {
                    values.iter().map(move |&x| {
                        let mut t = s.clone();
                        t.push(x);
                        t
                    })
                })
                .collect();
            if starts.len() > self.max_states {
                starts.truncate(self.max_states);
                ex.complete = false;
            }
        }
        let budgets = aut.budgets.len();
        for n in aut.graph.node_indices().filter(|&n| aut.graph[n].initial) {
            for v in &starts {
                let s = AbsState {
                    node: n.index(),
                    vals: v.clone(),
                    used: vec![0; budgets],
                };
                if index.contains_key(&key(&s)) {
                    continue;
                }
                index.insert(key(&s), ex.states.len());
                ex.states.push(s);
                ex.parent.push(None);
                ex.succ.push(Vec::new());
                queue.push_back(ex.states.len() - 1);
            }
        }
        let mut after = Vec::new();
        while let Some(i) = queue.pop_front() {
            let s = ex.states[i].clone();
            let mut moves: Vec<(AbsState, Move)> = Vec::new();
            if self.stays_unbounded(s.node, &s.vals, bounded) {
                moves.push((s.clone(), Move::Stay));
            }
            for (&e, lits) in &self.modes[s.node].takes {
                if !lits.iter().any(|l| self.lits_hold(l, &s.vals)) {
                    continue;
                }
                let rec = aut.edge_rec(e);
                if rec.budgets.iter().any(|&b| s.used[b] >= aut.budgets[b].max) {
                    continue; // the run stops by the budget here
                }
                aut.discrete.apply(e, &s.vals, &mut after);
                if after
                    .iter()
                    .zip(&self.bounds)
                    .any(|(x, b)| !(*x >= b[0] && *x <= b[1]))
                {
                    // The monitor stops the run here; without it (release
                    // builds) the run goes on, so the jump is explored too.
                    ex.out_of_bounds.push((i, e, after.clone()));
                }
                let mut used = s.used.clone();
                for &b in &rec.budgets {
                    used[b] += 1;
                }
                let (_, t) = aut.edge_ends(e);
                moves.push((
                    AbsState {
                        node: aut.node_of[&t].index(),
                        vals: after.clone(),
                        used,
                    },
                    Move::Edge(e),
                ));
            }
            for (t, mv) in moves {
                let k = key(&t);
                let j = match index.get(&k) {
                    Some(&j) => j,
                    None => {
                        if ex.states.len() >= self.max_states {
                            ex.complete = false;
                            continue;
                        }
                        index.insert(k, ex.states.len());
                        ex.states.push(t);
                        ex.parent.push(Some((i, mv)));
                        ex.succ.push(Vec::new());
                        queue.push_back(ex.states.len() - 1);
                        ex.states.len() - 1
                    }
                };
                ex.succ[i].push((j, mv));
            }
        }
        ex
    }

    /// The moves from an initial state to state `i`.
    pub(crate) fn path_to(&self, ex: &Explored, mut i: usize) -> Vec<(usize, Move)> {
        let mut out = Vec::new();
        while let Some((p, mv)) = ex.parent[i] {
            out.push((p, mv));
            i = p;
        }
        out.reverse();
        out
    }

    /// A cycle of the explored graph that uses only moves accepted by
    /// `keep` (as `(state, move)` pairs in order), if any.
    pub(crate) fn find_cycle(
        &self,
        ex: &Explored,
        keep: &dyn Fn(&AbsState, Move) -> bool,
    ) -> Option<Vec<(usize, Move)>> {
        let mut g: petgraph::graph::DiGraph<usize, Move> = petgraph::graph::DiGraph::new();
        let nodes: Vec<_> = (0..ex.states.len()).map(|i| g.add_node(i)).collect();
        for (i, succ) in ex.succ.iter().enumerate() {
            for &(j, mv) in succ {
                if keep(&ex.states[i], mv) {
                    g.add_edge(nodes[i], nodes[j], mv);
                }
            }
        }
        for scc in petgraph::algo::tarjan_scc(&g) {
            let members: BTreeSet<usize> = scc.iter().map(|n| n.index()).collect();
            let start = scc[0];
            let self_loop = g.edges_connecting(start, start).next().is_some();
            if members.len() < 2 && !self_loop {
                continue;
            }
            // Breadth-first from `start` back to it inside the component.
            let mut parent: HashMap<usize, (usize, Move)> = HashMap::new();
            let mut queue = VecDeque::from([start.index()]);
            let mut found = None;
            'bfs: while let Some(u) = queue.pop_front() {
                use petgraph::visit::EdgeRef;
                for er in g.edges(nodes[u]) {
                    let w = er.target().index();
                    if !members.contains(&w) {
                        continue;
                    }
                    if w == start.index() {
                        found = Some((u, *er.weight()));
                        break 'bfs;
                    }
                    if let std::collections::hash_map::Entry::Vacant(v) = parent.entry(w) {
                        v.insert((u, *er.weight()));
                        queue.push_back(w);
                    }
                }
            }
            let (last, mv) = found?;
            let mut cycle = vec![(last, mv)];
            let mut at = last;
            while at != start.index() {
                let (p, m) = parent[&at];
                cycle.push((p, m));
                at = p;
            }
            cycle.reverse();
            return Some(cycle);
        }
        None
    }

    /// Text of a sequence of moves: `q1 -(q1->q2)-> q2 -(stay)-> q2`.
    pub(crate) fn moves_text(&self, ex: &Explored, moves: &[(usize, Move)]) -> Vec<String> {
        moves
            .iter()
            .map(|&(i, mv)| {
                let q = &self.aut.graph[petgraph::graph::NodeIndex::new(ex.states[i].node)].name;
                match mv {
                    Move::Edge(e) => format!("{q} -({})->", self.aut.edge_rec(e).label),
                    Move::Stay => format!("{q} -(stay)->"),
                }
            })
            .collect()
    }

    /// Which nodes' stays are bounded by a declaration alone (a dwell budget).
    pub(crate) fn budgeted(&self) -> Vec<bool> {
        self.aut
            .discrete
            .dwell
            .iter()
            .map(|d| matches!(d, Dwell::Budget { .. }))
            .collect()
    }
}
