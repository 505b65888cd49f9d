// Helpers of the browser tests: start Chromium, read a run's files
// independently of the page (trace.tr, timeseries.csv, localization.csv,
// scene.json), decode a PNG screenshot.
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import zlib from "node:zlib";
import { spawnSync } from "node:child_process";
import { chromium } from "playwright-core";

export const CHROMIUM = process.env.MAUV_CHROMIUM || "/usr/bin/chromium";

// Flags that work on a closed network (no background connections).
export async function launch() {
  return chromium.launch({
    executablePath: CHROMIUM,
    args: [
      "--headless",
      "--no-sandbox",
      "--disable-gpu",
      "--disable-quic",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
    ],
  });
}

// Run `mauv run SCENARIO --out DIR`; returns DIR.
export function mauvRun(bin, root, scenario, out, extra = []) {
  fs.rmSync(out, { recursive: true, force: true });
  const r = spawnSync(bin, ["run", scenario, "--quiet", "--out", out, ...extra], { cwd: root, encoding: "utf8" });
  if (r.status !== 0) throw new Error(`mauv run ${scenario} failed (${r.status}): ${r.stderr}`);
  return out;
}

export function tempDir(tag) {
  return fs.mkdtempSync(path.join(os.tmpdir(), `mauv-browser-${tag}-`));
}

// "12.000000001" -> 12000000001 (exact integer ns).
export function ns(text) {
  const [s, f] = text.split(".");
  return Number(s) * 1e9 + Number(f);
}

// MAC lines of trace.tr: frames by uid with their send line and outcomes.
export function readTrace(file) {
  const frames = new Map();
  const order = [];
  const outcomes = [];
  for (const line of fs.readFileSync(file, "utf8").split("\n")) {
    if (!line) continue;
    const t = line.split(" ");
    if (t[3] !== "MAC") continue;
    const uid = Number(t[5]);
    if (t[0] === "s") {
      const f = { uid, t: ns(t[1]), node: Number(t[2].slice(1, -1)), kind: t[6], bits: Number(t[7]), line, rx: [] };
      frames.set(uid, f);
      order.push(f);
    } else {
      const o = { uid, t: ns(t[1]), node: Number(t[2].slice(1, -1)), why: t[4], line };
      frames.get(uid).rx.push(o);
      outcomes.push(o);
    }
  }
  return { frames: order, byUid: frames, outcomes };
}

function csv(file) {
  const [head, ...rows] = fs.readFileSync(file, "utf8").trim().split("\n");
  const h = head.split(",");
  return rows.map((r) => {
    const c = r.split(",");
    const o = {};
    h.forEach((k, i) => (o[k] = c[i]));
    return o;
  });
}

// timeseries.csv: per vehicle name, rows of {t (ns), x, y, psi}.
export function readTracks(file) {
  const by = new Map();
  for (const r of csv(file)) {
    if (!by.has(r.vehicle)) by.set(r.vehicle, []);
    by.get(r.vehicle).push({ t: Math.round(Number(r.t_s) * 1e9), x: Number(r.x_m), y: Number(r.y_m), psi: Number(r.psi_rad) });
  }
  return by;
}

// localization.csv rows.
export function readLocalization(file) {
  return csv(file).map((r) => ({
    t: Math.round(Number(r.t_s) * 1e9),
    obs: r.vehicle,
    nb: r.neighbour,
    en: Number(r.est_x_m) - Number(r.true_x_m),
    ee: Number(r.est_y_m) - Number(r.true_y_m),
  }));
}

// Linear interpolation of a track at t (ns).
export function trackAt(rows, t) {
  let i = rows.findIndex((r) => r.t > t) - 1;
  if (i === -2) i = rows.length - 1;
  if (i < 0) return null;
  const a = rows[i], b = rows[i + 1];
  if (!b) return { x: a.x, y: a.y, psi: a.psi };
  const u = (t - a.t) / (b.t - a.t);
  let d = b.psi - a.psi;
  d = Math.atan2(Math.sin(d), Math.cos(d));
  return { x: a.x + u * (b.x - a.x), y: a.y + u * (b.y - a.y), psi: a.psi + u * d };
}

// Everything a run directory holds, read without the page.
export function readRun(dir) {
  const scene = JSON.parse(fs.readFileSync(path.join(dir, "scene.json"), "utf8"));
  const trace = readTrace(path.join(dir, "trace.tr"));
  const ts = path.join(dir, "timeseries.csv");
  const loc = path.join(dir, "localization.csv");
  const tracks = fs.existsSync(ts) ? readTracks(ts) : new Map();
  const localization = fs.existsSync(loc) ? readLocalization(loc) : [];
  const air = (bits) => Math.round((bits / scene.bit_rate_bps) * 1e9);
  // A frame is in flight from its send time until its last outcome (or
  // its airtime, if nobody had it).
  for (const f of trace.frames) f.end = Math.max(f.t + air(f.bits), ...f.rx.map((o) => o.t));
  const position = (node, t) => {
    const n = scene.nodes[node];
    if (!n.vehicle) return { x: n.position_m[0], y: n.position_m[1] };
    return trackAt(tracks.get(n.name), t);
  };
  return { dir, scene, trace, tracks, localization, air, position };
}

// What the page should draw at t: frames in flight (uid -> centre, radius),
// vehicle positions, outcome marks.
export function expected(run, t, holdNs = 1e9) {
  const frames = run.trace.frames
    .filter((f) => f.t <= t && t < f.end)
    .map((f) => {
      const p = run.position(f.node, f.t);
      return { uid: f.uid, x: p.x, y: p.y, r_m: (run.scene.sound_speed_mps * (t - f.t)) / 1e9 };
    });
  const vehicles = [];
  for (const [name, rows] of run.tracks) {
    const p = trackAt(rows, t);
    if (p) vehicles.push({ name, ...p });
  }
  const outcomes = run.trace.outcomes
    .filter((o) => {
      const f = run.trace.byUid.get(o.uid);
      return o.t - run.air(f.bits) <= t && t < o.t + holdNs;
    })
    .map((o) => ({ uid: o.uid, node: o.node, state: t < o.t ? "receiving" : o.why === "---" ? "decoded" : "lost" }));
  return { frames, vehicles, outcomes };
}

// Decode an 8-bit RGB or RGBA, non-interlaced PNG (what Chromium writes).
export function decodePng(buf) {
  assertSig(buf);
  let off = 8, width = 0, height = 0, ctype = 0;
  const idat = [];
  while (off < buf.length) {
    const len = buf.readUInt32BE(off);
    const type = buf.toString("ascii", off + 4, off + 8);
    const data = buf.subarray(off + 8, off + 8 + len);
    if (type === "IHDR") {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      if (data[8] !== 8 || data[12] !== 0) throw new Error("only 8-bit non-interlaced PNGs");
      ctype = data[9];
    } else if (type === "IDAT") idat.push(data);
    else if (type === "IEND") break;
    off += 12 + len;
  }
  const bpp = ctype === 6 ? 4 : ctype === 2 ? 3 : 0;
  if (!bpp) throw new Error(`PNG colour type ${ctype} not handled`);
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * bpp;
  const px = Buffer.alloc(height * stride);
  for (let y = 0; y < height; y++) {
    const f = raw[y * (stride + 1)];
    const src = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= bpp ? px[y * stride + x - bpp] : 0;
      const b = y > 0 ? px[(y - 1) * stride + x] : 0;
      const c = x >= bpp && y > 0 ? px[(y - 1) * stride + x - bpp] : 0;
      let v = src[x];
      if (f === 1) v += a;
      else if (f === 2) v += b;
      else if (f === 3) v += (a + b) >> 1;
      else if (f === 4) {
        const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      px[y * stride + x] = v & 255;
    }
  }
  return { width, height, bpp, px };
}
function assertSig(buf) {
  const sig = [137, 80, 78, 71, 13, 10, 26, 10];
  if (!sig.every((b, i) => buf[i] === b)) throw new Error("not a PNG");
}

// Colour statistics of a region of a decoded PNG: distinct colours and the
// fraction of pixels that differ from the most common one.
export function colourStats(img, x0 = 0, y0 = 0, w = img.width, h = img.height) {
  const counts = new Map();
  for (let y = y0; y < y0 + h; y++)
    for (let x = x0; x < x0 + w; x++) {
      const i = (y * img.width + x) * img.bpp;
      const k = (img.px[i] << 16) | (img.px[i + 1] << 8) | img.px[i + 2];
      counts.set(k, (counts.get(k) || 0) + 1);
    }
  const top = Math.max(...counts.values());
  return { distinct: counts.size, nonBackground: 1 - top / (w * h) };
}
