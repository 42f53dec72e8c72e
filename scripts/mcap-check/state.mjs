// What the recording and live-view checks share: reading a CSV, and comparing a decoded nbar.State
// with its CSV row to the last bit.
/** The rows of an RFC 4180 CSV (quoted fields, doubled quotes). */
export function parseCsv(text) {
  const rows = [];
  let row = [], field = "", quoted = false;
  for (let i = 0; i < text.length; i++) {
    const c = text[i];
    if (quoted) {
      if (c === '"' && text[i + 1] === '"') { field += '"'; i++; }
      else if (c === '"') quoted = false;
      else field += c;
    } else if (c === '"') quoted = true;
    else if (c === ",") { row.push(field); field = ""; }
    else if (c === "\n" || c === "\r") {
      if (c === "\r" && text[i + 1] === "\n") i++;
      row.push(field); rows.push(row); row = []; field = "";
    } else field += c;
  }
  if (field !== "" || row.length) { row.push(field); rows.push(row); }
  return rows;
}

/** Compares a decoded nbar.State with its CSV row, value by value (the same double, -0 included). */
export function compareState(state, row, column, where) {
  const same = (name, value) => {
    const k = column.get(name);
    if (k === undefined) throw new Error(`${where}: no CSV column ${name}`);
    if (row[k] === "" || !Object.is(Number(row[k]), value)) {
      throw new Error(`${where}: ${name} is ${row[k]} in the CSV, ${value} in the recording`);
    }
    return 1;
  };
  let n = 0;
  if (String(state.step) !== row[column.get("step")]) throw new Error(`${where}: step ${state.step}`);
  n += same("t", state.t);
  for (const d of state.drivers) for (const f of ["value", "rate", "accel"]) n += same(`driver.${d.name}.${f}`, d[f]);
  for (const v of state.vectors) for (const f of ["r", "theta", "v", "omega", "a", "alpha"]) n += same(`${v.name}.${f}`, v[f]);
  for (const j of state.joints) for (const f of ["x", "y", "vx", "vy", "ax", "ay"]) n += same(`${j.name}.${f}`, j[f]);
  for (const c of state.centres) if (c.defined) { n += same(`${c.name}.x`, c.x); n += same(`${c.name}.y`, c.y); }
  for (const f of state.forces) if (f.defined) n += same(f.name, f.value);
  return n;
}
