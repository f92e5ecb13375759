//! Complex modes: orthogonality in the full state space, modal vs direct receptance, and the
//! on-disk cache (hit, corruption, bypass). A shorter track (20 bays) keeps the decomposition
//! well under a second; the method is the same as for the default track.

use faer::c64;
use railimpact::Scenario;
use railimpact::simulation::{track_cache_key, track_spec};
use railimpact::track::{CacheStatus, ModalBasis, TrackModel, receptance_direct};

fn small_scenario(cache_dir: &str) -> Scenario {
    let mut s = Scenario::default();
    s.mesh.bays = 20;
    s.mesh.fine_zone_half_length_m = 1.0;
    s.mesh.absorbing_length_m = 3.0;
    s.modes.max_frequency_hz = 10_000.0;
    s.modes.cache_dir = cache_dir.to_string();
    s
}

/// x^T A y for sparse A and complex vectors (unconjugated transpose).
fn form(a: &faer::sparse::SparseColMat<usize, f64>, x: &[c64], y: &[c64]) -> c64 {
    let a = a.as_ref();
    let mut s = c64::new(0.0, 0.0);
    for (j, &yj) in y.iter().enumerate().take(a.ncols()) {
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            s += x[i] * yj * v;
        }
    }
    s
}

/// P^T A_T P and P^T B_T P are diagonal with a_k = 1, b_k = -lambda_k, using the full FE
/// matrices (A_T = [[C, M], [M, 0]], B_T = [[K, 0], [0, -M]], P_k = [p_k; lambda_k p_k]):
/// a_jk = p_j^T C p_k + (lambda_j + lambda_k) p_j^T M p_k and
/// b_jk = p_j^T K p_k - lambda_j lambda_k p_j^T M p_k. Off-diagonal terms below 1e-7 of sqrt(|d_j d_k|) (the real
/// modes satisfy their residual check to 1e-6 relative, the reduced eigenproblem to ~1e-12),
/// checked on 40 modes spread over the spectrum.
#[test]
fn complex_modes_are_orthogonal() {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = small_scenario(&dir.path().display().to_string());
    let track = TrackModel::new(&track_spec(&s)).expect("track");
    let basis = ModalBasis::compute(&track, s.modes.max_frequency_hz).expect("modes");
    let n = basis.n_modes();
    let lam = basis.eigenvalues();
    let p = basis.modes();
    let picks: Vec<usize> = (0..40).map(|i| i * (n - 1) / 39).collect();
    let col = |k: usize| (0..track.n_dof()).map(|i| p[(i, k)]).collect::<Vec<c64>>();
    let cols: Vec<Vec<c64>> = picks.iter().map(|&k| col(k)).collect();
    let mut a = vec![vec![c64::new(0.0, 0.0); picks.len()]; picks.len()];
    let mut b = a.clone();
    for (x, &j) in picks.iter().enumerate() {
        for (y, &k) in picks.iter().enumerate() {
            let m = form(track.mass(), &cols[x], &cols[y]);
            a[x][y] = form(track.damping(), &cols[x], &cols[y]) + (lam[j] + lam[k]) * m;
            b[x][y] = form(track.stiffness(), &cols[x], &cols[y]) - lam[j] * lam[k] * m;
        }
    }
    for (x, &j) in picks.iter().enumerate() {
        assert!(
            (a[x][x] - c64::new(1.0, 0.0)).norm() < 1e-7,
            "a_{j} = {}",
            a[x][x]
        );
        assert!((b[x][x] + lam[j]).norm() < 1e-7 * lam[j].norm(), "b_{j}");
        for y in 0..picks.len() {
            if x != y {
                let sa = (a[x][x] * a[y][y]).norm().sqrt();
                let sb = (b[x][x] * b[y][y]).norm().sqrt();
                assert!(a[x][y].norm() < 1e-7 * sa, "a[{x}][{y}] = {}", a[x][y]);
                assert!(b[x][y].norm() < 1e-7 * sb, "b[{x}][{y}] = {}", b[x][y]);
            }
        }
    }
    // Conjugate pairs next to each other, decaying modes only.
    assert!(lam.iter().all(|l| l.re < 0.0));
}

/// The mode sum with residual flexibility reproduces the direct FE receptance, 50 Hz – 5 kHz,
/// at three rail points. The dropped modes (above the cutoff f_c) are represented by their
/// static flexibility only; the error of that is their missing dynamic part, of relative order
/// (f/f_c)^2. Asserted: error < 0.3 (f/f_c)^2 + 1e-4, for f_c = 10 kHz (default; measured
/// 7e-4 at 1 kHz, 1.5e-3 at 1.6 kHz, 3.5 % at 5 kHz) and f_c = 20 kHz (four times smaller
/// bound), which shows the convergence in the cutoff.
#[test]
fn modal_receptance_matches_direct() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut s = small_scenario(&dir.path().display().to_string());
    let track = TrackModel::new(&track_spec(&s)).expect("track");
    let freqs: Vec<f64> = (0..30)
        .map(|i| 50.0 * 100f64.powf(i as f64 / 29.0))
        .collect();
    for fc in [10_000.0, 20_000.0] {
        s.modes.max_frequency_hz = fc;
        let basis = ModalBasis::compute(&track, s.modes.max_frequency_hz).expect("modes");
        let mut worst_at = vec![0.0f64; freqs.len()];
        for x in [0.0, 0.33, 0.1] {
            let direct = receptance_direct(&track, x, &freqs).expect("direct");
            for (i, &f) in freqs.iter().enumerate() {
                let modal = basis.receptance(&track, x, x, f);
                let err = (modal - direct[i]).norm() / direct[i].norm();
                worst_at[i] = worst_at[i].max(err);
                let tol = 0.3 * (f / fc).powi(2) + 1e-4;
                assert!(
                    err < tol,
                    "f_c {fc}, x = {x}, {f:.0} Hz: relative error {err:.2e}"
                );
            }
        }
        for (f, e) in freqs.iter().zip(&worst_at) {
            eprintln!("f_c {fc} Hz, {f:.0} Hz: modal vs direct {e:.2e}");
        }
    }
    let basis = ModalBasis::compute(&track, s.modes.max_frequency_hz).expect("modes");
    // Transfer receptance (reciprocal: same value with the points swapped).
    let h12 = basis.receptance(&track, 0.0, 0.33, 300.0);
    let h21 = basis.receptance(&track, 0.33, 0.0, 300.0);
    assert!((h12 - h21).norm() < 1e-10 * h12.norm());
    let direct =
        railimpact::track::receptance::transfer_receptance_direct(&track, &[(0.0, 0.33)], &[300.0])
            .expect("direct");
    assert!((h12 - direct[0][0]).norm() < 1e-3 * h12.norm());
}

/// Second load is a cache hit with an identical basis; a corrupted file is detected
/// (checksum) and recomputed; no directory bypasses the cache; `clear` removes the file.
#[test]
fn modal_cache_round_trip_and_corruption() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut s = small_scenario(&dir.path().display().to_string());
    s.modes.max_frequency_hz = 3000.0;
    s.mesh.max_frequency_hz = 3000.0;
    let track = TrackModel::new(&track_spec(&s)).expect("track");
    let key = track_cache_key(&s);
    let cache_dir = Some(dir.path());
    let f_max = s.modes.max_frequency_hz;
    let (first, st1) = ModalBasis::load_or_compute(&track, f_max, &key, cache_dir).expect("first");
    let path = match st1 {
        CacheStatus::Stored(p) => p,
        other => panic!("expected Stored, got {other:?}"),
    };
    let (second, st2) =
        ModalBasis::load_or_compute(&track, f_max, &key, cache_dir).expect("second");
    assert_eq!(st2, CacheStatus::Hit(path.clone()));
    assert_eq!(first, second, "cache must restore the exact f64 bits");
    // Flip one byte in the middle of the payload.
    let mut bytes = std::fs::read(&path).expect("read");
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x55;
    std::fs::write(&path, &bytes).expect("write");
    let (third, st3) = ModalBasis::load_or_compute(&track, f_max, &key, cache_dir).expect("third");
    assert!(
        matches!(st3, CacheStatus::Replaced(_, ref r) if r.contains("checksum")),
        "{st3:?}"
    );
    assert_eq!(first, third);
    // A different track gets a different key.
    let mut other = s.clone();
    other.support.pad_stiffness_n_per_m *= 1.01;
    assert_ne!(track_cache_key(&other), key);
    let (_, st4) = ModalBasis::load_or_compute(&track, f_max, &key, None).expect("bypass");
    assert_eq!(st4, CacheStatus::Disabled);
    assert_eq!(railimpact::disk_cache::clear(dir.path()).expect("clear"), 1);
    assert!(!path.exists());
}

/// Eigenvalue pairs of two bases sorted alike (ascending Im, then Re).
fn sorted_eigenvalues(b: &ModalBasis) -> Vec<c64> {
    let mut l = b.eigenvalues().to_vec();
    l.sort_by(|x, y| x.im.total_cmp(&y.im).then(x.re.total_cmp(&y.re)));
    l
}

/// The mirror split (symmetric and antisymmetric blocks) against the whole track solved as one
/// block, on the symmetric 20-bay track: same mode count; eigenvalues within 1e-9 relative
/// (both are dense decompositions with error ~ n eps lambda_max / lambda_k of the whitened
/// problem, largest at the lowest, most damped modes; measured max 3.2e-10 here, 4.8e-10 on the
/// default track); the mode sum's receptance at three points, 50 Hz – 5 kHz, within 1e-8
/// (measured 1.8e-9); the split modes have exact parity p(R d) = +-s_d p(d), and the unsplit
/// modes of isolated eigenvalues (relative gap > 1e-4: 360 of 372) agree with them up to sign
/// within 1e-7 (measured 4.3e-9; eigenvector error ~ eps ||A|| / gap).
#[test]
fn mirror_split_agrees_with_the_whole_track() {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = small_scenario(&dir.path().display().to_string());
    let track = TrackModel::new(&track_spec(&s)).expect("track");
    let mirror = track.mirror_dofs().expect("the track is mirror-symmetric");
    let split = ModalBasis::compute(&track, s.modes.max_frequency_hz).expect("split");
    let whole = ModalBasis::compute_unsplit(&track, s.modes.max_frequency_hz).expect("whole");
    assert_eq!(split.n_modes(), whole.n_modes());
    let (ls, lw) = (sorted_eigenvalues(&split), sorted_eigenvalues(&whole));
    let worst = ls
        .iter()
        .zip(&lw)
        .map(|(a, b)| (a - b).norm() / b.norm())
        .fold(0.0, f64::max);
    eprintln!("split vs whole: eigenvalues {worst:.2e} relative");
    assert!(worst < 1e-9, "eigenvalues differ by {worst:.2e} relative");
    let freqs: Vec<f64> = (0..30)
        .map(|i| 50.0 * 100f64.powf(i as f64 / 29.0))
        .collect();
    let mut worst_receptance = 0.0f64;
    for x in [0.0, 0.33, 0.1] {
        for &f in &freqs {
            let (a, b) = (
                split.receptance(&track, x, x, f),
                whole.receptance(&track, x, x, f),
            );
            let d = (a - b).norm() / b.norm();
            worst_receptance = worst_receptance.max(d);
            assert!(
                d < 1e-8,
                "x = {x}, {f:.0} Hz: receptances differ by {d:.2e}"
            );
        }
    }
    let n = track.n_dof();
    let (ps, pw) = (split.modes(), whole.modes());
    let norm = |p: faer::MatRef<'_, c64>, k: usize| {
        (0..n).map(|i| p[(i, k)].norm_sqr()).sum::<f64>().sqrt()
    };
    eprintln!("split vs whole: receptance {worst_receptance:.2e} relative");
    let mut compared = 0;
    let mut worst_shape = 0.0f64;
    for k in 0..split.n_modes() {
        let lk = split.eigenvalues()[k];
        // Exact parity of the split modes.
        let parity = if (0..n).all(|d| ps[(mirror[d].0, k)] == ps[(d, k)] * mirror[d].1) {
            1.0
        } else {
            -1.0
        };
        for d in 0..n {
            assert_eq!(
                ps[(mirror[d].0, k)],
                ps[(d, k)] * (parity * mirror[d].1),
                "mode {k}"
            );
        }
        let gap = split
            .eigenvalues()
            .iter()
            .enumerate()
            .filter(|&(j, l)| j != k && (*l - lk.conj()).norm() > 0.0)
            .map(|(_, l)| (l - lk).norm() / lk.norm())
            .fold(f64::INFINITY, f64::min);
        if gap < 1e-4 {
            continue;
        }
        let j = (0..whole.n_modes())
            .min_by(|&a, &b| {
                (whole.eigenvalues()[a] - lk)
                    .norm()
                    .total_cmp(&(whole.eigenvalues()[b] - lk).norm())
            })
            .expect("modes");
        let scale = norm(pw, j);
        let (mut dp, mut dm) = (0.0, 0.0);
        for i in 0..n {
            dp += (ps[(i, k)] - pw[(i, j)]).norm_sqr();
            dm += (ps[(i, k)] + pw[(i, j)]).norm_sqr();
        }
        let d = dp.min(dm).sqrt() / scale;
        assert!(d < 1e-7, "mode {k} ({lk}): shapes differ by {d:.2e}");
        worst_shape = worst_shape.max(d);
        compared += 1;
    }
    eprintln!(
        "split vs whole: shapes of {compared} isolated modes of {} within {worst_shape:.2e}",
        split.n_modes()
    );
    assert!(
        compared > split.n_modes() / 2,
        "only {compared} isolated modes compared"
    );
}

/// The basis does not depend on the thread pool: the dense decompositions run with a fixed
/// degree of parallelism (module documentation of `track::modal`), so pools of 1 and 3 threads
/// give the same f64 bits.
#[test]
fn basis_is_bit_identical_for_any_pool_size() {
    let dir = tempfile::tempdir().expect("tempdir");
    let s = small_scenario(&dir.path().display().to_string());
    let track = TrackModel::new(&track_spec(&s)).expect("track");
    let in_pool = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| ModalBasis::compute(&track, s.modes.max_frequency_hz).expect("modes"))
    };
    assert_eq!(in_pool(1), in_pool(3));
}
