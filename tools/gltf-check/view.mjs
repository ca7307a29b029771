// Drives the page of `curvlod view` in headless Chromium: waits for it to load, moves the
// level slider to each position (as a user would, through the input element), and after each
// one records the page's own state (window.viewer) and a screenshot of the canvas
// (OUTDIR/level-K.png, and level-0-again.png); then turns the curvature colours on at the finest level
// (OUTDIR/colors-0.png). Prints one JSON object:
//   { levelCount, chains: [{ name, levels }], positions: [{ slider, level, shown, triangles,
//     perChain: [{ current, triangles }] }], colors: { triangles, perChain }, errors }
// Exit 0 when the page worked, 1 when it failed, 2 on usage errors, 3 when Chromium or the
// npm packages are missing (the caller skips then).
import { join } from "node:path";
import { launchChromium } from "./browser.mjs";

const [url, outDir] = process.argv.slice(2);
if (!url || !outDir) {
  console.error("usage: node view.mjs URL OUTDIR");
  process.exit(2);
}
const browser = await launchChromium();
let code = 0;
try {
  const tab = await browser.newPage({ viewport: { width: 900, height: 700 } });
  const consoleErrors = [];
  tab.on("pageerror", (e) => consoleErrors.push(String(e)));
  await tab.goto(url);
  await tab.waitForFunction(
    () => window.viewer && (window.viewer.ready || window.viewer.errors.length > 0),
    null, { timeout: 120000 },
  );
  const state = () => tab.evaluate(() => {
    const v = window.viewer;
    return {
      level: v.level, colors: v.colors, shown: v.shown, triangles: v.triangles,
      perChain: v.chains.map((c) => ({ current: c.current, triangles: c.triangles })),
      errors: v.errors,
    };
  });
  const settled = (level, colors) => tab.waitForFunction(
    ([k, c]) => {
      const v = window.viewer;
      return v.errors.length > 0
        || (v.pending === 0 && v.shown && v.shown.level === k && v.shown.colors === c);
    },
    [level, colors], { timeout: 120000 },
  );
  // Two frames, so that the screenshot holds what was enabled.
  const frames = () => tab.evaluate(() => new Promise((ok) =>
    requestAnimationFrame(() => requestAnimationFrame(ok))));
  const info = await tab.evaluate(() => ({
    levelCount: window.viewer.levelCount,
    chains: window.viewer.chains.map((c) => ({ name: c.name, levels: c.levels, loaded: c.loaded })),
    errors: window.viewer.errors,
  }));
  const result = { ...info, positions: [], colors: null };
  if (info.errors.length === 0) {
    const slider = tab.locator("#level");
    // From the coarsest to the finest, so that every position is a change.
    for (let k = info.levelCount - 1; k >= 0; k--) {
      await slider.fill(String(k));
      await settled(k, false);
      await frames();
      await tab.locator("#c").screenshot({ path: join(outDir, `level-${k}.png`) });
      result.positions.push({ slider: k, ...(await state()) });
    }
    // The finest level once more, after more frames: what a level's image differs by from
    // itself (nothing, if rendering is steady), against which the levels' differences count.
    await frames();
    await tab.locator("#c").screenshot({ path: join(outDir, "level-0-again.png") });
    await tab.locator("#colors").check();
    await settled(0, true);
    await frames();
    await tab.locator("#c").screenshot({ path: join(outDir, "colors-0.png") });
    result.colors = await state();
  }
  result.errors = [...(await state()).errors, ...consoleErrors];
  console.log(JSON.stringify(result));
  if (result.errors.length > 0) code = 1;
} catch (e) {
  console.error(String(e));
  code = 1;
} finally {
  await browser.close();
}
process.exit(code);
