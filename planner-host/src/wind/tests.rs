use super::field::idw;
use super::sounding::{from_direction_deg, wind_from_report, SoundingError, Soundings};
use super::uncertain::{sector_start_rad, CellWind};
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const HEADER: &str = "station,lat_deg,lon_deg,height_m,wind_speed_mps,wind_dir_deg\n";

fn parse(body: &str) -> Result<Soundings, SoundingError> {
    Soundings::parse("test.csv", format!("{HEADER}{body}"), &[])
}

#[test]
fn from_convention_gives_the_way_the_air_moves() {
    // A wind FROM the west (270°) moves the air east; FROM the north (0°) moves it south.
    let w = wind_from_report(10.0, 270.0);
    assert!((w.x - 10.0).abs() < 1e-12 && w.y.abs() < 1e-12);
    let n = wind_from_report(4.0, 0.0);
    assert!(n.x.abs() < 1e-12 && (n.y + 4.0).abs() < 1e-12);
    assert!((from_direction_deg(wind_from_report(7.0, 123.0)) - 123.0).abs() < 1e-9);
}

#[test]
fn height_interpolation_is_linear_in_components() {
    // 1000 m: 10 m/s FROM 270 (east +10); 2000 m: 20 m/s FROM 180 (north +20).
    let s = parse("A,35,-97,1000,10,270\nA,35,-97,2000,20,180\n").unwrap();
    let st = &s.stations[0];
    let w = st.wind_at(1250.0).unwrap();
    // By hand: east = 0.75·10 + 0.25·0 = 7.5; north = 0.75·0 + 0.25·20 = 5.
    assert!((w.x - 7.5).abs() < 1e-9 && (w.y - 5.0).abs() < 1e-9, "{w:?}");
    let top = st.wind_at(2000.0).unwrap();
    assert!((top.y - 20.0).abs() < 1e-9);
}

#[test]
fn height_outside_the_profile_names_station_and_height() {
    let s = parse("KXYZ,35,-97,1000,10,270\nKXYZ,35,-97,2000,20,180\n").unwrap();
    let e = s.stations[0].wind_at(2500.0).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("KXYZ") && text.contains("2500"), "{text}");
    assert!(s.stations[0].wind_at(999.0).is_err());
}

#[test]
fn idw_matches_hand_computation() {
    let points = [Vector2::new(1.0e3, 0.0), Vector2::new(0.0, 3.0e3)];
    let values = [Vector2::new(4.0, 0.0), Vector2::new(0.0, 8.0)];
    // Weights 1/1000 and 1/3000 → 3/4 and 1/4.
    let w = idw(Vector2::zeros(), &points, &values);
    assert!((w.x - 3.0).abs() < 1e-12 && (w.y - 2.0).abs() < 1e-12, "{w:?}");
    // Within a metre of a station: its own value.
    let at = idw(Vector2::new(1.0e3, 0.5), &points, &values);
    assert_eq!(at, values[0]);
}

#[test]
fn malformed_rows_name_file_and_line() {
    let cases = [
        ("A,35,-97,1000,10\n", 2, "6 columns"),
        ("A,35,-97,1000,10,270\nA,35,-97,abc,10,270\n", 3, "height_m"),
        ("A,35,-97,1000,-1,270\n", 2, "wind_speed_mps must be within 0"),
        ("A,35,-97,1000,1e308,270\n", 2, "wind_speed_mps must be within 0"),
        ("A,35,-97,1000,10,400\n", 2, "wind_dir_deg"),
        ("A,35,-97,2000,10,270\nA,35,-97,1000,10,270\n", 3, "increase"),
        ("A,95,-97,1000,10,270\n", 2, "out of range"),
        ("A,35,-97,1000,NaN,270\n", 2, "finite"),
    ];
    for (body, line, needle) in cases {
        let e = parse(body).unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with(&format!("test.csv:{line}: ")) && text.contains(needle), "{body:?}: {text}");
    }
    // A UTF-8 byte-order mark before the header is not part of it.
    let bom = Soundings::parse("bom.csv", format!("\u{feff}{HEADER}A,35,-97,1000,10,270\n"), &[]).unwrap();
    assert_eq!(bom.stations.len(), 1);
    let header = Soundings::parse("h.csv", "a,b\n".into(), &[]).unwrap_err();
    assert!(header.to_string().starts_with("h.csv:1:"));
}

#[test]
fn station_filter_keeps_only_listed_and_rejects_missing() {
    let body = "A,35,-97,1000,10,270\nB,36,-97,1000,10,270\n";
    let s = Soundings::parse("t.csv", format!("{HEADER}{body}"), &["B".to_string()]).unwrap();
    assert_eq!(s.stations.len(), 1);
    assert_eq!(s.stations[0].id, "B");
    let e = Soundings::parse("t.csv", format!("{HEADER}{body}"), &["C".to_string()]).unwrap_err();
    assert!(e.to_string().contains("station C"));
}

#[test]
fn builtin_plains_has_the_seven_stations() {
    let s = Soundings::load(super::sounding::BUILTIN_PLAINS, None, &[]).unwrap();
    let ids: Vec<&str> = s.stations.iter().map(|s| s.id.as_str()).collect();
    assert_eq!(ids.len(), 7);
    for id in ["KFWD", "KDDC", "KAMA", "KSGF", "KSHV", "KTOP", "KLZK"] {
        assert!(ids.contains(&id), "{id}");
    }
}

/// Modified Bessel I0 by its power series (converges fast for the κ used here).
fn bessel_i0(x: f64) -> f64 {
    let mut term = 1.0;
    let mut sum = 1.0;
    for k in 1..200 {
        term *= (x / 2.0) * (x / 2.0) / (k as f64 * k as f64);
        sum += term;
    }
    sum
}

#[test]
fn sector_masses_sum_to_one_and_match_a_fine_integral() {
    for &(kappa, from_deg) in &[(8.2, 251.916), (0.5, 10.0), (40.0, 90.0)] {
        let wind = CellWind::new(wind_from_report(3.5756, from_deg), kappa, 0.2);
        let total: f64 = wind.sector_mass.iter().sum();
        assert!((total - 1.0).abs() < 1e-12);
        let norm = 2.0 * std::f64::consts::PI * bessel_i0(kappa);
        for k in 0..8 {
            // Midpoint rule with 200,000 points of the normalised Eq. 6 density.
            let n = 200_000;
            let h = std::f64::consts::FRAC_PI_4 / n as f64;
            let fine: f64 = (0..n)
                .map(|i| {
                    let t = sector_start_rad(k) + (i as f64 + 0.5) * h;
                    (kappa * (t - wind.toward_rad).cos()).exp() / norm * h
                })
                .sum();
            assert!(
                (wind.sector_mass[k] - fine).abs() < 1e-7,
                "κ {kappa} sector {k}: {} vs {fine}",
                wind.sector_mass[k]
            );
        }
    }
}

#[test]
fn conditional_samples_stay_in_their_sector_and_follow_the_density() {
    let wind = CellWind::new(wind_from_report(5.0, 251.916), 8.2, 0.2);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for k in 0..8 {
        for _ in 0..2000 {
            let (w, theta) = wind.sample_in(k, &mut rng);
            assert_eq!(policy_runtime::sector_of(theta.sin() as f32, theta.cos() as f32), Some(k as u8));
            if w.norm() > 1e-3 {
                assert_eq!(policy_runtime::sector_of(w.x as f32, w.y as f32), Some(k as u8));
            }
        }
    }
    // Unconditional sector draws follow the masses (χ²-free check: each share within 4σ).
    let n = 40_000;
    let mut counts = [0usize; 8];
    for _ in 0..n {
        counts[wind.sample_sector(&mut rng)] += 1;
    }
    for (k, (&count, &p)) in counts.iter().zip(&wind.sector_mass).enumerate() {
        let sd = (p * (1.0 - p) / n as f64).sqrt();
        assert!((count as f64 / n as f64 - p).abs() <= 4.0 * sd + 1e-9, "sector {k}");
    }
}

#[test]
fn speed_is_normal_with_relative_spread_and_never_negative() {
    let wind = CellWind::new(Vector2::new(0.0, 4.0), 8.2, 0.5);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let draws: Vec<f64> = (0..50_000).map(|_| wind.sample_speed(&mut rng)).collect();
    assert!(draws.iter().all(|&w| w >= 0.0));
    let mean = draws.iter().sum::<f64>() / draws.len() as f64;
    // Normal(4, 2²) truncated at 0 (2σ): mean = 4 + 2·φ(2)/Φ(2) ≈ 4.1100.
    assert!((mean - 4.1100).abs() < 0.03, "{mean}");
    let calm = CellWind::new(Vector2::new(0.0, 4.0), 8.2, 0.0);
    assert_eq!(calm.sample_speed(&mut rng), 4.0);
}

/// The bit-reading direction draw of the transition build is the same value as the quantile of
/// `u = bits·2⁻⁵³`, exactly, for random bits and for the ends of every knot interval.
#[test]
fn unit_at_bits_equals_the_quantile_of_the_same_uniform() {
    use rand::Rng;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for (kappa, mean) in
        [(0.0, Vector2::new(0.0, 0.0)), (2.0, Vector2::new(3.0, -1.0)), (40.0, Vector2::new(-8.0, 2.0))]
    {
        let wind = CellWind::new(mean, kappa, 0.1);
        for k in 0..8 {
            let sampler = wind.sampler(k);
            let knot_edges = (0..128u64).flat_map(|j| [j << 46, (j << 46) | ((1 << 46) - 1)]);
            let random = (0..2000).map(|_| rng.random::<u64>() >> 11);
            for bits in knot_edges.chain(random) {
                let u = bits as f64 * (1.0 / (1u64 << 53) as f64);
                assert_eq!(sampler.unit_at_bits(bits), sampler.quantile(u).0, "κ {kappa}, sector {k}, bits {bits:#x}");
            }
        }
    }
}

/// Geopotential metres become geometric ones by z = R·H/(R − H): +63 m at 20 km (the figure of the
/// data's README), nothing at sea level, order kept; a height beyond 1 000 km is refused with its line.
#[test]
fn geopotential_heights_are_converted_to_geometric_metres() {
    use super::sounding::geometric_from_geopotential_m;
    assert_eq!(geometric_from_geopotential_m(0.0), 0.0);
    assert!((geometric_from_geopotential_m(20_000.0) - 20_063.1).abs() < 0.05);
    assert!((geometric_from_geopotential_m(15_000.0) - 15_035.5).abs() < 0.05);
    let s = parse("A,35,-97,19000,10,270\nA,35,-97,20000,20,270\n").unwrap();
    let z = s.clone().to_geometric();
    let heights: Vec<f64> = z.stations[0].levels.iter().map(|l| l.height_m).collect();
    assert_eq!(heights, [geometric_from_geopotential_m(19_000.0), geometric_from_geopotential_m(20_000.0)]);
    // The wind at a geometric height is the sounding's at the matching geopotential height (up to the
    // conversion's slight curvature between two levels).
    let at = geometric_from_geopotential_m(19_500.0);
    assert!((z.stations[0].wind_at(at).unwrap() - s.stations[0].wind_at(19_500.0).unwrap()).norm() < 1e-3);
    let e = parse("A,35,-97,2e6,10,270\n").unwrap_err();
    assert_eq!(e.to_string(), "test.csv:2: height_m must be within ±1000000 m (2000000)");
}

/// The scenario's `wind.heights` decides whether the soundings are converted: the default (radiosondes,
/// geopotential) gives the wind of the converted profile, `"geometric"` the file's numbers as they are.
#[test]
fn the_scenario_says_what_the_sounding_heights_are() {
    use crate::grid::Geometry;
    use crate::scenario::{Mode, Scenario, SoundingHeights};
    let mut s = Scenario::default_scenario();
    assert_eq!(s.wind.heights, SoundingHeights::Geopotential);
    let g = Geometry::new(&s, Mode::ThreeD);
    let raw = Soundings::load(super::sounding::BUILTIN_PLAINS, None, &s.wind.stations).unwrap();
    let converted = super::WindModel::build(&s, &g).unwrap();
    let expected = super::WindModel::from_soundings(raw.clone().to_geometric(), &g, s.wind.kappa, s.wind.rho).unwrap();
    assert!(converted.cells.iter().zip(&expected.cells).all(|(a, b)| a.mean_mps == b.mean_mps));
    s.wind.heights = SoundingHeights::Geometric;
    let as_is = super::WindModel::build(&s, &g).unwrap();
    let plain = super::WindModel::from_soundings(raw, &g, s.wind.kappa, s.wind.rho).unwrap();
    assert!(as_is.cells.iter().zip(&plain.cells).all(|(a, b)| a.mean_mps == b.mean_mps));
    let moved = converted.cells.iter().zip(&as_is.cells).filter(|(a, b)| a.mean_mps != b.mean_mps).count();
    assert_eq!(moved, converted.cells.len(), "a 60 m shift changes the wind of every cell");
    let bad = Scenario::from_toml(
        &crate::scenario::DEFAULT_TOML.replace("heights = \"geopotential\"", "heights = \"pressure\""),
        "bad",
    )
    .unwrap_err();
    assert!(bad.to_string().contains("pressure"), "{bad}");
}

/// No input makes the speed draw loop forever: a NaN mean (which the scenario's ranges exclude) ends
/// after the bounded rejection tries.
#[test]
fn the_speed_draw_is_bounded_even_for_a_nan_mean() {
    let wind = CellWind::new(Vector2::new(f64::NAN, 1.0), 8.2, 0.2);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let w = wind.sample_speed(&mut rng);
    assert_eq!(w, 0.0, "past the bound the inverse CDF of NaN clamps to the truncation point");
}

/// `P(calm)` is the truncated Normal's mass below the threshold, checked against values computed here
/// from `erfc` tables (Φ(0) = ½, Φ(−1) = 0.158655, Φ(−5) = 2.8665e-7) and against the frequency of
/// speeds below the threshold in unconditioned draws; the nine observation masses sum to one.
#[test]
fn calm_mass_is_the_speed_law_below_the_threshold() {
    // Mean 0.5 m/s, σ = 0.1: P(speed < 0.5 | speed ≥ 0) = (½ − Φ(−5)) / (1 − Φ(−5)).
    let weak = CellWind::new(Vector2::new(0.3, 0.4), 8.2, 0.2);
    let expected = (0.5 - 2.8665e-7) / (1.0 - 2.8665e-7);
    assert!((weak.calm_mass(0.5) - expected).abs() < 1e-6, "{}", weak.calm_mass(0.5));
    // Mean 5 m/s, σ = 4.5, threshold 0.5: (Φ(−1) − Φ(−10/9)) / (1 − Φ(−10/9)); Φ(−10/9) = 0.133260.
    let wide = CellWind::new(Vector2::new(0.0, 5.0), 8.2, 0.9);
    let expected = (0.158_655 - 0.133_260) / (1.0 - 0.133_260);
    assert!((wide.calm_mass(0.5) - expected).abs() < 1e-5, "{}", wide.calm_mass(0.5));
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let n = 200_000;
    let below = (0..n).filter(|_| wide.sample_speed(&mut rng) < 0.5).count() as f64 / n as f64;
    assert!((below - expected).abs() < 4.0 * (expected * (1.0 - expected) / n as f64).sqrt(), "{below} vs {expected}");
    for wind in [&weak, &wide] {
        let m = wind.observation_mass(0.5);
        assert!((m.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert_eq!(m[8], wind.calm_mass(0.5));
    }
    // A calm mean wind is calm with probability 1 (no division by zero), with any threshold.
    let still = CellWind::new(Vector2::new(0.0, 0.0), 8.2, 0.2);
    assert_eq!((still.calm_mass(0.5), still.calm_mass(0.0)), (1.0, 1.0));
    assert_eq!(still.observation_mass(0.5)[..8], [0.0; 8]);
    // Threshold 0: nothing is calm but a zero speed.
    assert_eq!(wide.calm_mass(0.0), 0.0);
}

/// Draws conditioned on an observation respect it: a sector's speeds are at least the threshold, calm's
/// below it, also where the interval is deep in a tail (inverse CDF rather than rejection).
#[test]
fn observed_speed_laws_stay_in_their_interval() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for mean in [0.05, 0.3, 0.6, 3.0, 12.0] {
        let wind = CellWind::new(Vector2::new(mean, 0.0), 8.2, 0.2);
        for _ in 0..2_000 {
            let calm = wind.observed_speed_law(8, 0.5).sample(&mut rng);
            let sector = wind.observed_speed_law(2, 0.5).sample(&mut rng);
            assert!((0.0..0.5).contains(&calm), "mean {mean}: calm {calm}");
            assert!(sector >= 0.5 && sector.is_finite(), "mean {mean}: sector {sector}");
        }
    }
}
