//! Station soundings: the radiosonde CSV of `planner-host/data` (`station,lat_deg,lon_deg,height_m,wind_speed_mps,wind_dir_deg`,
//! direction the wind blows FROM, clockwise from north) and the per-station height interpolation (Eq. 4).
//!
//! The format has six plain columns and no quoting, so it is read line by line: that keeps every error
//! message to the file and line at fault.

use nalgebra::Vector2;
use std::collections::BTreeMap;
use thiserror::Error;

/// Name of the embedded copy of the seven Southern Plains soundings.
pub const BUILTIN_PLAINS: &str = "builtin:iem-plains-1999-05-04-00z";
const BUILTIN_PLAINS_CSV: &str = include_str!("../../data/iem-plains-1999-05-04-00z.csv");
const HEADER: &str = "station,lat_deg,lon_deg,height_m,wind_speed_mps,wind_dir_deg";

/// Errors reading the wind source (soundings or a gridded forecast) or interpolating it.
#[derive(Debug, Error, PartialEq)]
pub enum SoundingError {
    /// A gridded forecast that cannot be read or does not cover the grid.
    #[error(transparent)]
    Gridded(#[from] super::gridded::GriddedError),
    /// `wind.time` is not a UTC RFC 3339 time.
    #[error("wind.time: {0}")]
    BadTime(String),
    /// A sounding of another archive (IGRA2, Wyoming) that cannot be read or used.
    #[error(transparent)]
    Station(#[from] super::station_source::StationError),
    /// The file could not be read.
    #[error("{file}: cannot read: {reason}")]
    Io {
        /// File.
        file: String,
        /// OS error text.
        reason: String,
    },
    /// An unknown `builtin:` name.
    #[error("wind.soundings: unknown builtin {0:?} (known: {BUILTIN_PLAINS})")]
    UnknownBuiltin(String),
    /// The first line is not the expected header.
    #[error("{file}:1: header must be `{HEADER}`")]
    BadHeader {
        /// File.
        file: String,
    },
    /// A data row that cannot be used.
    #[error("{file}:{line}: {reason}")]
    BadRow {
        /// File.
        file: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A station asked for in `wind.stations` is not in the file.
    #[error("wind.stations: station {station} is not in {file}")]
    MissingStation {
        /// Station id.
        station: String,
        /// File.
        file: String,
    },
    /// No station left to interpolate from.
    #[error("{file}: no soundings to use")]
    Empty {
        /// File.
        file: String,
    },
    /// A height outside a station's profile: we never extrapolate.
    #[error("station {station}: height {height_m} m is outside its sounding ({low_m}–{high_m} m); no extrapolation")]
    OutsideProfile {
        /// Station id.
        station: String,
        /// The requested height, m.
        height_m: f64,
        /// Lowest level, m.
        low_m: f64,
        /// Highest level, m.
        high_m: f64,
    },
}

/// One level of a sounding, as a wind vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Level {
    /// Height above sea level, m.
    pub height_m: f64,
    /// Wind (east, north), m/s, the way the air moves.
    pub wind_mps: Vector2<f64>,
}

/// One station's profile, levels sorted by height.
#[derive(Clone, Debug, PartialEq)]
pub struct Station {
    /// Station id, e.g. `KAMA`.
    pub id: String,
    /// Launch-site latitude, degrees north.
    pub lat_deg: f64,
    /// Launch-site longitude, degrees east.
    pub lon_deg: f64,
    /// Levels, ascending in height.
    pub levels: Vec<Level>,
}

/// The soundings in use and the text they came from (for the fingerprint).
#[derive(Clone, Debug)]
pub struct Soundings {
    /// Where they came from (file path or builtin name).
    pub origin: String,
    /// The exact file contents.
    pub text: String,
    /// Stations, in first-seen order.
    pub stations: Vec<Station>,
}

/// The Earth radius of the geopotential-to-geometric height conversion, m (the value of the US Standard
/// Atmosphere 1976, the value radiosonde archives use for geopotential height).
pub const EARTH_RADIUS_M: f64 = 6_356_766.0;

/// The largest wind speed a soundings row may give, m/s: twice the strongest jet stream ever measured
/// (about 110 m/s), and far inside what the planner's arithmetic (squares of speeds) can hold.
pub const MAX_WIND_SPEED_MPS: f64 = 250.0;

/// The largest height a soundings row may give, m (in either sign): 1 000 km.
pub const MAX_HEIGHT_M: f64 = 1.0e6;

/// Geometric height above sea level, m, of the geopotential height `geopotential_m` (gpm):
/// `z = R·H/(R − H)`. At 20 000 gpm it is 20 063 m.
pub fn geometric_from_geopotential_m(geopotential_m: f64) -> f64 {
    EARTH_RADIUS_M * geopotential_m / (EARTH_RADIUS_M - geopotential_m)
}

/// Converts a meteorological report (speed, direction FROM) to the (east, north) vector the air moves along:
/// `east = −speed·sin(from)`, `north = −speed·cos(from)` (docs/architecture.md §2).
pub fn wind_from_report(speed_mps: f64, from_deg: f64) -> Vector2<f64> {
    let from = from_deg.to_radians();
    Vector2::new(-speed_mps * from.sin(), -speed_mps * from.cos())
}

/// The meteorological direction (degrees, FROM, clockwise from north, in [0, 360)) of a wind vector.
pub fn from_direction_deg(wind_mps: Vector2<f64>) -> f64 {
    let toward = wind_mps.x.atan2(wind_mps.y).to_degrees();
    (toward + 180.0).rem_euclid(360.0)
}

/// The path of `wind.soundings`: relative to the scenario file's folder when there is one.
pub fn source_path(source: &str, base_dir: Option<&std::path::Path>) -> std::path::PathBuf {
    match base_dir {
        Some(dir) => dir.join(source),
        None => std::path::PathBuf::from(source),
    }
}

/// Reads a text source file: `(origin, text)`, the error naming the file.
pub fn read_source(source: &str, base_dir: Option<&std::path::Path>) -> Result<(String, String), SoundingError> {
    let path = source_path(source, base_dir);
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(&path)
        .map_err(|e| SoundingError::Io { file: origin.clone(), reason: e.to_string() })?;
    Ok((origin, text))
}

impl Soundings {
    /// Loads `source` (`builtin:<name>` or a path, resolved against `base_dir`) keeping only `stations`
    /// (all when empty).
    pub fn load(
        source: &str,
        base_dir: Option<&std::path::Path>,
        stations: &[String],
    ) -> Result<Soundings, SoundingError> {
        let (origin, text) = if let Some(name) = source.strip_prefix("builtin:") {
            if source != BUILTIN_PLAINS {
                return Err(SoundingError::UnknownBuiltin(name.to_string()));
            }
            (source.to_string(), BUILTIN_PLAINS_CSV.to_string())
        } else {
            read_source(source, base_dir)?
        };
        Soundings::parse(&origin, text, stations)
    }

    /// The same soundings with every level's height converted from geopotential to geometric metres
    /// ([`geometric_from_geopotential_m`]; the conversion is increasing, so the order of the levels stays).
    pub fn to_geometric(mut self) -> Soundings {
        for station in &mut self.stations {
            for level in &mut station.levels {
                level.height_m = geometric_from_geopotential_m(level.height_m);
            }
        }
        self
    }

    /// Parses CSV text; `origin` names it in errors.
    pub fn parse(origin: &str, text: String, keep: &[String]) -> Result<Soundings, SoundingError> {
        let bad = |line: usize, reason: String| SoundingError::BadRow { file: origin.to_string(), line, reason };
        // A UTF-8 byte-order mark (as spreadsheet programs write) is not part of the header.
        let body = text.strip_prefix('\u{feff}').unwrap_or(&text);
        let mut lines = body.lines().enumerate();
        match lines.next() {
            Some((_, h)) if h.trim_end() == HEADER => {}
            _ => return Err(SoundingError::BadHeader { file: origin.to_string() }),
        }
        let mut order: Vec<String> = Vec::new();
        let mut by_id: BTreeMap<String, Station> = BTreeMap::new();
        for (i, raw) in lines {
            let line = i + 1;
            let row = raw.trim_end();
            if row.is_empty() {
                continue;
            }
            let fields: Vec<&str> = row.split(',').collect();
            if fields.len() != 6 {
                return Err(bad(line, format!("expected 6 columns, found {}", fields.len())));
            }
            let id = fields[0].trim();
            if id.is_empty() {
                return Err(bad(line, "empty station id".into()));
            }
            let mut nums = [0.0f64; 5];
            const NAMES: [&str; 5] = ["lat_deg", "lon_deg", "height_m", "wind_speed_mps", "wind_dir_deg"];
            for (k, value) in fields[1..].iter().enumerate() {
                nums[k] = value
                    .trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| bad(line, format!("{} is not a finite number: {value:?}", NAMES[k])))?;
            }
            let [lat, lon, height, speed, dir] = nums;
            if lat.abs() > 90.0 || lon.abs() > 180.0 {
                return Err(bad(line, format!("lat/lon ({lat}, {lon}) out of range")));
            }
            // Far beyond any sounding, and it keeps the geopotential conversion's R − H positive.
            if !(-MAX_HEIGHT_M..=MAX_HEIGHT_M).contains(&height) {
                return Err(bad(line, format!("height_m must be within ±{MAX_HEIGHT_M} m ({height})")));
            }
            if !(0.0..=MAX_WIND_SPEED_MPS).contains(&speed) {
                return Err(bad(line, format!("wind_speed_mps must be within 0 … {MAX_WIND_SPEED_MPS} m/s ({speed})")));
            }
            if !(0.0..=360.0).contains(&dir) {
                return Err(bad(line, format!("wind_dir_deg must be in [0, 360] ({dir})")));
            }
            if !keep.is_empty() && !keep.iter().any(|k| k == id) {
                continue;
            }
            let station = by_id.entry(id.to_string()).or_insert_with(|| {
                order.push(id.to_string());
                Station { id: id.to_string(), lat_deg: lat, lon_deg: lon, levels: Vec::new() }
            });
            if (station.lat_deg - lat).abs() > 1e-9 || (station.lon_deg - lon).abs() > 1e-9 {
                return Err(bad(line, format!("station {id} changes position within the file")));
            }
            if let Some(last) = station.levels.last() {
                if height <= last.height_m {
                    return Err(bad(
                        line,
                        format!("station {id}: heights must increase ({height} m after {} m)", last.height_m),
                    ));
                }
            }
            station.levels.push(Level { height_m: height, wind_mps: wind_from_report(speed, dir) });
        }
        for k in keep {
            if !by_id.contains_key(k) {
                return Err(SoundingError::MissingStation { station: k.clone(), file: origin.to_string() });
            }
        }
        let stations: Vec<Station> = order.into_iter().filter_map(|id| by_id.remove(&id)).collect();
        if stations.is_empty() {
            return Err(SoundingError::Empty { file: origin.to_string() });
        }
        Ok(Soundings { origin: origin.to_string(), text, stations })
    }
}

impl Station {
    /// The wind at `height_m` by linear interpolation of the (east, north) components between the two
    /// bracketing levels (Eq. 4). Outside the profile is an error: no silent extrapolation.
    pub fn wind_at(&self, height_m: f64) -> Result<Vector2<f64>, SoundingError> {
        let outside = || SoundingError::OutsideProfile {
            station: self.id.clone(),
            height_m,
            low_m: self.levels.first().map_or(f64::NAN, |l| l.height_m),
            high_m: self.levels.last().map_or(f64::NAN, |l| l.height_m),
        };
        profile_at(&self.levels, height_m).ok_or_else(outside)
    }
}

/// The wind at `height_m` on a profile of levels ascending in height: linear in the (east, north)
/// components between the two bracketing levels (Eq. 4), a level's own value at its height, `None`
/// outside the profile.
pub fn profile_at(levels: &[Level], height_m: f64) -> Option<Vector2<f64>> {
    let upper = levels.partition_point(|l| l.height_m < height_m);
    let hi = levels.get(upper)?;
    if hi.height_m == height_m {
        return Some(hi.wind_mps);
    }
    let lo = levels.get(upper.checked_sub(1)?)?;
    // Eq. 4: w(H) = w1·(H − H2)/(H1 − H2) + w2·(H − H1)/(H2 − H1).
    let t = (height_m - lo.height_m) / (hi.height_m - lo.height_m);
    Some(lo.wind_mps * (1.0 - t) + hi.wind_mps * t)
}
