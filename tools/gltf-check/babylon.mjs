// Loads a GLB in Babylon.js (which implements MSFT_lod) inside headless Chromium and prints
// one JSON object: whether the MSFT_lod extension was active, the LOD levels Babylon reported
// loading (onNodeLODsLoadedObservable), the meshes it shows at the end, and, for k = 1..levels,
// the triangles it shows when limited to the k lowest-detail levels (so every level is seen). Exit 0 when loading worked, 1 when it failed, 2 on usage errors, 3 when Chromium or
// the npm packages are missing (the caller skips then).
import { createServer } from "node:http";
import { readFileSync } from "node:fs";
import { fileURLToPath } from "node:url";
import { dirname, join } from "node:path";
import { launchChromium } from "./browser.mjs";

const here = dirname(fileURLToPath(import.meta.url));
const [file, screenshot] = process.argv.slice(2);
if (!file) {
  console.error("usage: node babylon.mjs FILE.glb [SCREENSHOT.png]");
  process.exit(2);
}
const page = `<!doctype html><html><body style="margin:0">
<canvas id="c" width="512" height="512"></canvas>
<script src="/babylon.js"></script>
<script src="/babylonjs.loaders.js"></script>
<script>
window.result = (async () => {
  // EXT_meshopt_compression's decoder from the local npm copy, not Babylon's CDN.
  BABYLON.MeshoptCompression.Configuration = { decoder: { url: "/meshopt_decoder.js" } };
  const canvas = document.getElementById("c");
  let engine, webgl = true;
  try { engine = new BABYLON.Engine(canvas, true, { preserveDrawingBuffer: true }); }
  catch (e) { webgl = false; engine = new BABYLON.NullEngine(); }
  // One load; maxLODs limits MSFT_lod to that many levels counted from the lowest detail.
  const load = async (maxLODs) => {
    const scene = new BABYLON.Scene(engine);
    const out = { msftLod: false, levelsLoaded: [], errors: [] };
    let plugin;
    BABYLON.SceneLoader.OnPluginActivatedObservable.addOnce((loader) => {
      plugin = loader;
      loader.onExtensionLoadedObservable.add((ext) => {
        if (ext.name === "MSFT_lod") {
          out.msftLod = true;
          if (maxLODs) ext.maxLODsToLoad = maxLODs;
          ext.onNodeLODsLoadedObservable.add((index) => out.levelsLoaded.push(index));
        }
      });
    });
    try {
      await BABYLON.SceneLoader.AppendAsync("/", "model.glb", scene);
      await plugin.whenCompleteAsync();
    } catch (e) { out.errors.push(String((e && e.message) || e)); }
    out.meshes = scene.meshes
      .filter((m) => m.getTotalIndices() > 0)
      .map((m) => ({ name: m.name, triangles: m.getTotalIndices() / 3, enabled: m.isEnabled() }));
    out.triangles = out.meshes.reduce((n, m) => n + m.triangles, 0);
    out.materials = scene.materials.filter((m) => !m.name.startsWith("__")).map((m) => m.name);
    out.textures = scene.textures.filter((t) => t.name && !t.name.startsWith("data:")).length;
    return { scene, out };
  };
  const { scene, out } = await load(0);
  const result = { webgl, ...out, perLevel: [] };
  scene.createDefaultCameraOrLight(true, true, true);
  scene.activeCamera.alpha += Math.PI / 4;
  scene.render();
  // The lowest-detail-first loads show what each level holds: perLevel[k-1] is the scene
  // Babylon shows with k levels loaded (k = 1 is the lowest detail alone).
  for (let k = 1; k <= out.levelsLoaded.length; k++) {
    const { scene: s, out: o } = await load(k);
    result.perLevel.push({ maxLODsToLoad: k, triangles: o.triangles, errors: o.errors });
    s.dispose();
  }
  return result;
})();
</script></body></html>`;

const files = {
  "/": ["text/html", () => page],
  "/babylon.js": ["text/javascript", () => readFileSync(join(here, "node_modules/babylonjs/babylon.js"))],
  "/babylonjs.loaders.js": [
    "text/javascript",
    () => readFileSync(join(here, "node_modules/babylonjs-loaders/babylonjs.loaders.js")),
  ],
  "/meshopt_decoder.js": [
    "text/javascript",
    () => readFileSync(join(here, "node_modules/meshoptimizer/meshopt_decoder.cjs")),
  ],
  "/model.glb": ["model/gltf-binary", () => readFileSync(file)],
};
const server = createServer((req, res) => {
  const entry = files[req.url.split("?")[0]];
  if (!entry) {
    res.writeHead(404).end();
    return;
  }
  res.writeHead(200, { "content-type": entry[0] }).end(entry[1]());
});
await new Promise((ok) => server.listen(0, "127.0.0.1", ok));
const port = server.address().port;

const browser = await launchChromium();
let code = 0;
try {
  const tab = await browser.newPage();
  await tab.goto(`http://127.0.0.1:${port}/`);
  const result = await tab.evaluate(() => window.result);
  if (screenshot) await tab.locator("#c").screenshot({ path: screenshot });
  console.log(JSON.stringify(result));
  if (result.errors.length > 0) code = 1;
} catch (e) {
  console.error(String(e));
  code = 1;
} finally {
  await browser.close();
  server.close();
}
process.exit(code);
