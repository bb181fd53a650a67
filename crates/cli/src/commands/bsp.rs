//! `armdyn bsp`.

use crate::print::*;

pub(crate) fn bsp(
    mass: f64,
    height: f64,
    sex: armdyn_bsp::Sex,
    table: armdyn_bsp::Table,
    json: bool,
    out: &mut String,
) -> Result<()> {
    use armdyn_bsp::{Anthropometry, SegmentLengths};
    let who = Anthropometry {
        mass_kg: mass,
        height_m: height,
        sex,
    };
    let lengths = SegmentLengths::from_stature(height, sex)
        .map_err(|e| armdyn::Error::from(e).context("--height"))?;
    let bsp = armdyn_bsp::body_segment_parameters(table, &who, &lengths).map_err(|e| {
        armdyn::Error::from(e).context(format!(
            "table {table} for {} kg, {} m, {sex}",
            armdyn_bsp::value_text(mass),
            armdyn_bsp::value_text(height)
        ))
    })?;
    if json {
        outln!(out, "{}", to_json(&bsp)?);
    } else {
        outp!(out, "{}", armdyn_bsp::render_table(&bsp));
    }
    Ok(())
}
