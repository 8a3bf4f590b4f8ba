// How the page writes its numbers: volumes rounded to what a glass can be read to, and the
// server's own rates (docs/wire.md), which are "measuring" until the server has measured them
// and 0 while the world is paused.

/** A volume in mL, to whole millilitres in a container that holds 20 mL or more (else 0.1 mL). */
export function formatMl(volume, capacity) {
  if (!Number.isFinite(volume)) return '–';
  return capacity >= 20 ? Math.round(volume).toString() : volume.toFixed(1);
}

/** A rate from the server: `null` or absent means it is still being measured. */
export function formatRate(value, digits = 0) {
  return Number.isFinite(value) ? value.toFixed(digits) : 'measuring';
}

/** The server's rates in the state (`state.serverRates`), or nulls when it sent none yet. */
export function serverRates(state) {
  const r = state.serverRates;
  return {
    stepsPerSecond: r && Number.isFinite(r.stepsPerSecond) ? r.stepsPerSecond : null,
    framesPerSecond: r && Number.isFinite(r.framesPerSecond) ? r.framesPerSecond : null,
  };
}
