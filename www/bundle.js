// Which build of a page's bundle this browser loads: the one with wasm SIMD (every browser
// since 2023: Chrome 91, Firefox 89, Safari 16.4) or, where SIMD is missing (an iPad left on
// iOS 15), the compatibility build without it, which `cargo xtask web` and the show PC package
// make (`cargo xtask show` makes only the first). ?bundle=compat forces the second.

// The smallest module that uses a SIMD instruction (wasm-feature-detect's).
const SIMD_PROBE = new Uint8Array([
  0, 97, 115, 109, 1, 0, 0, 0, 1, 5, 1, 96, 0, 1, 123, 3, 2, 1, 0, 10, 10, 1, 8, 0, 65, 0,
  253, 15, 253, 98, 11,
]);

export const hasWasmSimd = () => WebAssembly.validate(SIMD_PROBE);

// Whether this page loads the compatibility build.
export const wantsCompat = () => !hasWasmSimd()
  || new URLSearchParams(location.search).get('bundle') === 'compat';

// Whether `name`'s loader is missing from www/pkg (not built yet), after a failed start.
export async function isMissing(name) {
  const answer = await fetch(`./pkg/${name}.js`, { method: 'HEAD' }).catch(() => null);
  return answer?.status === 404;
}
