// What the browser scripts share: a timed log line and a named step that says which step failed.

/** A logger whose lines carry `name` and the seconds since it was made. */
export function logger(name) {
  const started = Date.now();
  return (msg) => console.error(`[${name} ${((Date.now() - started) / 1000).toFixed(1).padStart(6)}s] ${msg}`);
}

/** Runs `fn` as a named step: logged with its time, and any failure names the step. */
export async function step(log, name, fn) {
  const t0 = Date.now();
  log(`${name} …`);
  try {
    const out = await fn();
    log(`${name}: ok (${((Date.now() - t0) / 1000).toFixed(1)} s)`);
    return out;
  } catch (e) {
    throw new Error(`step "${name}" failed: ${e && e.message ? e.message : e}`);
  }
}

/** `getJson(path)` for the server at `baseUrl` with `token`: the parsed body, or an error naming
 * the path and the status. */
export function jsonGetter(baseUrl, token) {
  return async (p) => {
    const res = await fetch(baseUrl + p, { headers: { Accept: 'application/json', Authorization: `Bearer ${token}` } });
    if (!res.ok) throw new Error(`GET ${p} -> HTTP ${res.status}: ${await res.text()}`);
    return res.json();
  };
}
