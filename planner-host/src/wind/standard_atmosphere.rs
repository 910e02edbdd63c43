//! Geopotential height from pressure by the US Standard Atmosphere 1976 (NOAA/NASA/USAF, *U.S.
//! Standard Atmosphere, 1976*, NOAA-S/T 76-1562, Washington DC 1976), for gridded files that give winds
//! on pressure levels but no geopotential (e.g. a NetCDF file with `U`, `V` on `lev` only).
//!
//! Below 86 km the standard's temperature is linear in geopotential height `H` in seven layers
//! (its Table 4: base heights `H_b`, lapse rates `L_b`, base temperatures `T_b`) and the pressure
//! follows hydrostatically (its Eq. 33a, 33b); inverted for `H`:
//!
//! * `L_b ≠ 0`: `H = H_b + (T_b / L_b)·((P / P_b)^(−R*·L_b / (g₀·M₀)) − 1)`
//! * `L_b = 0`: `H = H_b − (R*·T_b / (g₀·M₀))·ln(P / P_b)`
//!
//! with `R*` = 8.31432 J mol⁻¹ K⁻¹, `g₀` = 9.80665 m s⁻², `M₀` = 0.0289644 kg mol⁻¹ and the base pressures
//! `P_b` of the standard's tables. Used from the surface (1013.25 hPa) to 71 km (3.956 Pa), the layers
//! the standard defines by these formulas here; outside that range there is no height.

/// g₀, m s⁻² (the standard's; also the WMO's for geopotential metres).
pub const G0_MPS2: f64 = 9.80665;
/// R*, J mol⁻¹ K⁻¹ (the standard's value, not the 2019 SI one).
const R_STAR: f64 = 8.31432;
/// M₀, kg mol⁻¹.
const M0_KG_PER_MOL: f64 = 0.028_964_4;

/// One layer: base geopotential height (m'), lapse rate (K/m'), base temperature (K), base pressure (Pa).
struct Layer {
    base_gpm: f64,
    lapse_k_per_gpm: f64,
    base_k: f64,
    base_pa: f64,
}

/// The standard's layers 0–6 (Table 4; base pressures from its Table I at those heights).
const LAYERS: [Layer; 7] = [
    Layer { base_gpm: 0.0, lapse_k_per_gpm: -0.0065, base_k: 288.15, base_pa: 101_325.0 },
    Layer { base_gpm: 11_000.0, lapse_k_per_gpm: 0.0, base_k: 216.65, base_pa: 22_632.06 },
    Layer { base_gpm: 20_000.0, lapse_k_per_gpm: 0.001, base_k: 216.65, base_pa: 5_474.889 },
    Layer { base_gpm: 32_000.0, lapse_k_per_gpm: 0.0028, base_k: 228.65, base_pa: 868.0187 },
    Layer { base_gpm: 47_000.0, lapse_k_per_gpm: 0.0, base_k: 270.65, base_pa: 110.9063 },
    Layer { base_gpm: 51_000.0, lapse_k_per_gpm: -0.0028, base_k: 270.65, base_pa: 66.938_87 },
    Layer { base_gpm: 71_000.0, lapse_k_per_gpm: -0.002, base_k: 214.65, base_pa: 3.956_420 },
];

/// The geopotential height (m') of pressure `pressure_hpa`, from 1013.25 hPa (0 m') up to 71 km
/// (0.03956 hPa); `None` outside that range or for a pressure that is not a finite number.
pub fn geopotential_m_from_pressure_hpa(pressure_hpa: f64) -> Option<f64> {
    let p_pa = pressure_hpa * 100.0;
    let top = &LAYERS[LAYERS.len() - 1];
    if !(p_pa.is_finite() && p_pa <= LAYERS[0].base_pa && p_pa >= top.base_pa) {
        return None;
    }
    // The layer whose base pressure is the smallest one ≥ p (the top's base closes the range).
    let layer = LAYERS.iter().rev().find(|l| l.base_pa >= p_pa).unwrap_or(&LAYERS[0]);
    let ratio = p_pa / layer.base_pa;
    let scale = R_STAR / (G0_MPS2 * M0_KG_PER_MOL);
    Some(if layer.lapse_k_per_gpm == 0.0 {
        layer.base_gpm - scale * layer.base_k * ratio.ln()
    } else {
        layer.base_gpm + layer.base_k / layer.lapse_k_per_gpm * (ratio.powf(-scale * layer.lapse_k_per_gpm) - 1.0)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heights_match_the_standards_tabulated_pressures() {
        // The surface: 1013.25 hPa is 0 m'.
        assert!(geopotential_m_from_pressure_hpa(1013.25).unwrap().abs() < 1e-9);
        // The standard pressure levels of the stratosphere, as the standard tabulates them by pressure:
        // 50 hPa ↔ 20 576 gpm, 10 hPa ↔ 31 055 gpm; 100 hPa 16 180, 70 hPa 18 442, 30 hPa 23 849 gpm.
        for (p_hpa, h_gpm) in
            [(100.0, 16_180.0), (70.0, 18_442.0), (50.0, 20_576.0), (30.0, 23_849.0), (10.0, 31_055.0)]
        {
            let h = geopotential_m_from_pressure_hpa(p_hpa).unwrap();
            assert!((h - h_gpm).abs() < 1.0, "{p_hpa} hPa: {h} m' (standard {h_gpm})");
        }
    }

    #[test]
    fn heights_are_continuous_at_layer_bases_and_none_outside() {
        for layer in &LAYERS[1..LAYERS.len() - 1] {
            let p = layer.base_pa / 100.0;
            let below = geopotential_m_from_pressure_hpa(p * (1.0 + 1e-9)).unwrap();
            let above = geopotential_m_from_pressure_hpa(p * (1.0 - 1e-9)).unwrap();
            assert!((below - layer.base_gpm).abs() < 0.5 && (above - layer.base_gpm).abs() < 0.5, "{p} hPa");
        }
        let top = geopotential_m_from_pressure_hpa(LAYERS[6].base_pa / 100.0).unwrap();
        assert!((top - 71_000.0).abs() < 0.5, "{top}");
        assert_eq!(geopotential_m_from_pressure_hpa(1013.3), None);
        assert_eq!(geopotential_m_from_pressure_hpa(0.03), None);
        assert_eq!(geopotential_m_from_pressure_hpa(f64::NAN), None);
    }
}
