//! `imulab field`: the World Magnetic Model's field at a place and date.

use imulab_core::geomag::{self, ModelField};

use super::common::{model_field, write_stdout};

/// `imulab field`'s arguments.
#[expect(
    clippy::doc_markdown,
    reason = "the field docs are clap's --help text: plain words, not Markdown"
)]
#[derive(Clone, Debug, clap::Args, PartialEq)]
pub struct FieldArgs {
    /// The place: LAT,LON or LAT,LON,ALT_M, in degrees north and east and metres above the WGS-84
    /// ellipsoid (GPS height; 0 if left out), e.g. 52.52,13.405,34.
    #[arg(long, value_name = "LAT,LON[,ALT_M]", allow_hyphen_values = true)]
    pub location: String,
    /// The date, YYYY-MM-DD (default: today, UTC).
    #[arg(long, value_name = "YYYY-MM-DD")]
    pub date: Option<String>,
    /// Print one JSON object (keys total_ut, horizontal_ut, north_ut, east_ut, down_ut,
    /// inclination_deg, declination_deg, model, date, uncertainty, …).
    #[arg(long)]
    pub json: bool,
}

/// Print the field, its inclination and declination with the model's uncertainty.
pub fn run(args: &FieldArgs) -> Result<(), String> {
    let location = geomag::parse_location(&args.location).map_err(|e| e.to_string())?;
    let (field, date) = model_field(&location, args.date.as_deref())?;
    let text = if args.json {
        json(&field, &location, &date)
    } else {
        text(&field, &location, &date)
    };
    write_stdout(&text)
}

fn json(f: &ModelField, l: &geomag::Location, date: &str) -> String {
    let u = &f.uncertainty;
    let value = serde_json::json!({
        "model": geomag::MODEL_NAME,
        "date": date,
        "decimal_year": f.decimal_year,
        "latitude_deg": l.latitude_rad.to_degrees(),
        "longitude_deg": l.longitude_rad.to_degrees(),
        "altitude_m": l.altitude_m,
        "total_ut": f.total_ut(),
        "horizontal_ut": f.horizontal_ut(),
        "north_ut": f.north_ut(),
        "east_ut": f.east_ut(),
        "down_ut": f.down_ut(),
        "inclination_deg": f.inclination_rad().to_degrees(),
        "declination_deg": f.declination_rad().to_degrees(),
        "uncertainty": {
            "total_ut": u.total_ut,
            "horizontal_ut": u.horizontal_ut,
            "north_ut": u.north_ut,
            "east_ut": u.east_ut,
            "down_ut": u.down_ut,
            "inclination_deg": u.inclination_rad.to_degrees(),
            "declination_deg": u.declination_rad.to_degrees(),
        },
        "within_model_years": f.within_model_years(),
    });
    format!("{value:#}\n")
}

fn text(f: &ModelField, l: &geomag::Location, date: &str) -> String {
    let u = &f.uncertainty;
    let (lat, lon) = (l.latitude_rad.to_degrees(), l.longitude_rad.to_degrees());
    let ns = if lat >= 0.0 { 'N' } else { 'S' };
    let ew = if lon >= 0.0 { 'E' } else { 'W' };
    let decl = f.declination_rad().to_degrees();
    let decl_side = if decl >= 0.0 { "east" } else { "west" };
    format!(
        "{model} at {alat:.4}° {ns}, {alon:.4}° {ew}, {alt:.0} m above the WGS-84 ellipsoid, \
         {date} ({year:.3})\n\
         total field    {total:7.2} µT ± {ut:.2}\n\
         horizontal     {h:7.2} µT ± {uh:.2}\n\
         north          {n:7.2} µT ± {un:.2}\n\
         east           {e:7.2} µT ± {ue:.2}\n\
         down           {d:7.2} µT ± {ud:.2}\n\
         inclination    {incl:7.2}° ± {ui:.2}  (below the horizontal{dip})\n\
         declination    {adecl:7.2}° {decl_side} ± {udecl:.2}  (true heading = magnetic + \
         {decl:.2}°)\n",
        model = geomag::MODEL_NAME,
        alat = lat.abs(),
        alon = lon.abs(),
        alt = l.altitude_m,
        year = f.decimal_year,
        total = f.total_ut(),
        ut = u.total_ut,
        h = f.horizontal_ut(),
        uh = u.horizontal_ut,
        n = f.north_ut(),
        un = u.north_ut,
        e = f.east_ut(),
        ue = u.east_ut,
        d = f.down_ut(),
        ud = u.down_ut,
        incl = f.inclination_rad().to_degrees(),
        ui = u.inclination_rad.to_degrees(),
        dip = if f.down_ut() < 0.0 {
            "; negative: it points up, south of the magnetic equator"
        } else {
            ""
        },
        adecl = decl.abs(),
        udecl = u.declination_rad.to_degrees(),
    )
}
