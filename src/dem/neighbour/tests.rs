use super::*;
use crate::dem::dim::Dim3;
use crate::geometry::wall::Shape;
use glam::DVec3;

/// Uniform numbers in [0, 1) from a fixed seed (a 64-bit LCG).
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A fixed plane z = `z` facing up.
fn floor(z: f64) -> Wall<DVec3> {
    Wall {
        shape: Shape::Plane {
            point: DVec3::new(0.0, 0.0, z),
            normal: DVec3::Z,
        },
        material: 0,
        velocity: DVec3::ZERO,
        start_time: 0.0,
        stop_time: f64::INFINITY,
        remove_at: f64::INFINITY,
    }
}

/// A list's generation is its own: a clone, a list read back from a
/// checkpoint and a rebuilt list each get a new one.
#[test]
fn generations_are_never_shared() {
    let mut nl = NeighbourList::<Dim3>::new(1e-4);
    let first = nl.generation();
    let clone = nl.clone();
    assert_ne!(clone.generation(), first);
    let text = serde_json::to_string(&nl).unwrap();
    let read: NeighbourList<Dim3> = serde_json::from_str(&text).unwrap();
    assert_ne!(read.generation(), first);
    assert_ne!(read.generation(), clone.generation());
    assert_eq!(nl.generation(), first, "reading leaves the original's");
    nl.renew_generation();
    assert_ne!(nl.generation(), first);
}

/// The merge gives each new key the history of the same old key and a
/// fresh one to a key that is new; old keys that are gone are passed
/// over.
#[test]
fn merge_history_matches_keys() {
    let hist = |f: f64| ContactHistory::<DVec3> {
        active: true,
        normal_force: f,
        ..Default::default()
    };
    let old_hist = vec![hist(1.0), hist(2.0), hist(3.0), hist(4.0)];
    let mut old = vec![];
    old_keys(&[9u64, 2, 5, 7], |&k| k, &mut old);
    assert_eq!(old, vec![(2, 1), (5, 2), (7, 3), (9, 0)]);
    let mut new_hist = vec![];
    let new = [1u64, 5, 6, 9];
    merge_history(&old, &old_hist, 4, |m| new[m], &mut new_hist);
    let forces: Vec<f64> = new_hist.iter().map(|h| h.normal_force).collect();
    assert_eq!(forces, vec![0.0, 3.0, 0.0, 1.0]);
    assert_eq!(new_hist[0], ContactHistory::default());
}

/// Across a rebuild that reorders the storage, every pair and wall
/// pair that is still a candidate keeps its own history (found by the
/// particles' ids), and every new candidate starts fresh.
#[test]
fn histories_follow_their_pairs_through_a_reordering() {
    let mut p = Particles::<Dim3>::default();
    let mut rnd = uniform(99);
    for id in 0..800 {
        let x = DVec3::new(rnd() * 0.02, rnd() * 0.02, rnd() * 0.01);
        p.push(id, x, DVec3::ZERO, DVec3::ZERO, 3e-4, 1000.0, 0);
    }
    let walls = [floor(0.0)];
    let mut nl = NeighbourList::<Dim3>::new(4e-4);
    nl.rebuild(&mut p, &walls, 0.0, &None);
    // A history that names its pair: normal_force from the ids.
    let pair_mark = |a: u64, b: u64| (a * 1000 + b) as f64;
    let wall_mark = |a: u64| -(a as f64) - 1.0;
    let mut old_pairs = std::collections::HashSet::new();
    let mut hist = nl.pair_hist.to_aligned();
    for (q, h) in nl.pairs.iter().zip(hist.iter_mut()) {
        let (a, b) = q.key(&p);
        *h = ContactHistory {
            active: true,
            normal_force: pair_mark(a, b),
            ..Default::default()
        };
        old_pairs.insert((a, b));
    }
    nl.pair_hist = PairHistories::from_aligned(&hist);
    let mut old_walls = std::collections::HashSet::new();
    for (q, h) in nl.walls.iter().zip(nl.wall_hist.iter_mut()) {
        let a = q.key(&p).0;
        *h = ContactHistory {
            active: true,
            normal_force: wall_mark(a),
            ..Default::default()
        };
        old_walls.insert(a);
    }
    // Move every particle by up to 1.5 cell widths: the cell order
    // changes, some pairs stay, some go and some are new.
    let ids_before = p.id.clone();
    for x in &mut p.pos {
        *x += DVec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 2.0e-3;
    }
    nl.rebuild(&mut p, &walls, 0.0, &None);
    assert_ne!(p.id, ids_before, "the storage was not reordered");
    let (mut kept, mut fresh) = (0, 0);
    for (q, h) in nl.pairs.iter().zip(&nl.pair_hist.to_aligned()) {
        let (a, b) = q.key(&p);
        if old_pairs.contains(&(a, b)) {
            assert!(h.active && h.normal_force == pair_mark(a, b), "{a}-{b}");
            kept += 1;
        } else {
            assert_eq!(*h, ContactHistory::default(), "{a}-{b}");
            fresh += 1;
        }
    }
    assert!(kept > 50 && fresh > 50, "kept {kept}, fresh {fresh}");
    let (mut kept, mut fresh) = (0, 0);
    for (q, h) in nl.walls.iter().zip(&nl.wall_hist) {
        let a = q.key(&p).0;
        if old_walls.contains(&a) {
            assert!(h.active && h.normal_force == wall_mark(a), "{a}");
            kept += 1;
        } else {
            assert_eq!(*h, ContactHistory::default(), "{a}");
            fresh += 1;
        }
    }
    assert!(kept > 5 && fresh > 5, "walls: kept {kept}, fresh {fresh}");
}

/// The in-place permutation gives `v[k] = old v[perm[k]]`, as a copy
/// through a second array would, for a scrambled permutation with cycles
/// of every length and fixed points, and reuses its bit set.
#[test]
fn in_place_permutation_matches_a_gather() {
    let n = 1000usize;
    let mut perm: Vec<u32> = (0..n as u32).collect();
    let mut state = 7u64;
    for k in (1..n).rev() {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        if k % 7 != 0 {
            perm.swap(k, (state >> 33) as usize % (k + 1));
        }
    }
    let old: Vec<u64> = (0..n as u64).map(|k| k * 31 + 5).collect();
    let want: Vec<u64> = perm.iter().map(|&k| old[k as usize]).collect();
    let mut seen = vec![0; n.div_ceil(64)];
    for _ in 0..2 {
        let mut v = old.clone();
        permute(&mut v, &perm, &mut seen);
        assert_eq!(v, want);
    }
}

/// The linked-cell search finds exactly the pairs an O(N²) search finds,
/// with and without a periodic axis (along z and along x, where a row
/// of cells is not one run), for a loose set and for a dense one of
/// small and large spheres in which most particles have more than 64
/// candidates (the second pass tests them again). The list is in
/// storage-key order with the lower id first, and the same on 1 and
/// 2 threads.
#[test]
fn linked_cells_match_brute_force() {
    let pool = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    };
    let (one, two) = (pool(1), pool(2));
    for (count, side, r_min, r_span, min_pairs) in [
        (600, 0.02, 2e-4, 3e-4, 50),
        (1500, 0.004, 5e-5, 4.5e-4, 20_000),
    ] {
        for periodic in [None, Some(2), Some(0)].map(|axis| {
            axis.map(|axis| PeriodicAxis {
                axis,
                min: 0.0,
                max: if axis == 2 { side / 2.0 } else { side },
            })
        }) {
            let mut p = Particles::<Dim3>::default();
            let mut rnd = uniform(12345);
            for id in 0..count {
                let x = DVec3::new(rnd() * side, rnd() * side, rnd() * side / 2.0);
                let r = r_min + r_span * rnd();
                p.push(id, x, DVec3::ZERO, DVec3::ZERO, r, 1000.0, 0);
            }
            let mut nl = NeighbourList::<Dim3>::new(1e-4);
            let mut p2 = p.clone();
            let mut nl2 = NeighbourList::<Dim3>::new(1e-4);
            one.install(|| nl.rebuild(&mut p, &[], 0.0, &periodic));
            two.install(|| nl2.rebuild(&mut p2, &[], 0.0, &periodic));
            assert_eq!(nl.pairs, nl2.pairs, "1 and 2 threads");
            assert_eq!(p.id, p2.id);
            let mut brute = vec![];
            for i in 0..p.len() {
                for j in i + 1..p.len() {
                    let cut = p.radius[i] + p.radius[j] + 1e-4;
                    if separation(&periodic, p.pos[i], p.pos[j]).length_squared() < cut * cut {
                        brute.push((p.id[i].min(p.id[j]), p.id[i].max(p.id[j])));
                    }
                }
            }
            brute.sort_unstable();
            let keys: Vec<u64> = nl
                .pairs
                .iter()
                .map(|q| storage_key(q.first, q.second))
                .collect();
            assert!(keys.windows(2).all(|w| w[0] < w[1]), "storage-key order");
            assert!(
                nl.pairs
                    .iter()
                    .all(|q| p.id[q.first as usize] < p.id[q.second as usize])
            );
            let mut found: Vec<_> = nl.pairs.iter().map(|q| q.key(&p)).collect();
            found.sort_unstable();
            assert_eq!(found, brute, "{count} particles, {periodic:?}");
            assert!(found.len() > min_pairs, "{count}: {} pairs", found.len());
        }
    }
}

/// The wall candidates are every (particle, wall) within the skin,
/// in storage order and then by wall, with up to 64 walls (the bits)
/// and with more (the serial search).
#[test]
fn wall_candidates_match_brute_force() {
    let mut p = Particles::<Dim3>::default();
    for id in 0..500u64 {
        let f = id as f64;
        let x = DVec3::new((f * 0.37).fract(), (f * 0.61).fract(), (f * 0.13).fract()) * 0.01;
        p.push(id, x, DVec3::ZERO, DVec3::ZERO, 2e-4, 1000.0, 0);
    }
    for count in [6, 70] {
        let walls: Vec<_> = (0..count).map(|k| floor(k as f64 * 1.3e-4)).collect();
        let mut nl = NeighbourList::<Dim3>::new(1e-4);
        nl.rebuild(&mut p, &walls, 0.0, &None);
        let mut brute = vec![];
        for i in 0..p.len() {
            for (w, wall) in walls.iter().enumerate() {
                if wall.proximity(p.pos[i], 0.0).distance < p.radius[i] + 1e-4 {
                    brute.push(WallPair {
                        particle: i as u32,
                        wall: w as u32,
                    });
                }
            }
        }
        assert_eq!(nl.walls, brute, "{count} walls");
        assert!(nl.walls.len() > 100, "{count} walls: {}", nl.walls.len());
    }
}
