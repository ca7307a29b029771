// What the browser checks share: headless Chromium (Debian's, or $CHROMIUM) through
// playwright-core, with software WebGL. Exits 3 when either is missing, so that the Rust test
// calling the check can tell "cannot run here" from "failed".
import { existsSync } from "node:fs";

export async function launchChromium() {
  const chromium = process.env.CHROMIUM ?? "/usr/bin/chromium";
  if (!existsSync(chromium)) {
    console.error(`chromium not found at ${chromium}`);
    process.exit(3);
  }
  let playwright;
  try {
    playwright = await import("playwright-core");
  } catch {
    console.error("playwright-core is not installed (npm ci in tools/gltf-check)");
    process.exit(3);
  }
  return playwright.chromium.launch({
    executablePath: chromium,
    args: [
      "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
      "--disable-background-networking", "--disable-component-update", "--disable-sync",
      "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
    ],
  });
}
