// An independent KTX 2 writer for the tests: makes a cube map with the npm
// package ktx-parse's write() (not ibl's writer), R32G32B32A32_SFLOAT, face
// size 4, 2 levels, texel (x, y) of GL slot s of level k holding
//   R = 1 + s + 0.125 x, G = 2 + 0.0625 y, B = 3 + 10 k, A = 0.5
// (all exact in binary32), and the key KTXorientation = rd.
// Usage: node ktx2_make.mjs KTX_PARSE_MODULE OUT_FILE
import { writeFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';

const [modulePath, out] = process.argv.slice(2);
const ktx = await import(pathToFileURL(modulePath).href);
const c = ktx.createDefaultContainer();
c.vkFormat = ktx.VK_FORMAT_R32G32B32A32_SFLOAT;
c.typeSize = 4;
c.pixelWidth = 4;
c.pixelHeight = 4;
c.faceCount = 6;
c.levelCount = 2;
const dfd = c.dataFormatDescriptor[0];
dfd.colorModel = ktx.KHR_DF_MODEL_RGBSDA;
dfd.colorPrimaries = ktx.KHR_DF_PRIMARIES_BT709;
dfd.transferFunction = ktx.KHR_DF_TRANSFER_LINEAR;
dfd.bytesPlane = [16, 0, 0, 0, 0, 0, 0, 0];
dfd.samples = [0, 1, 2, 15].map((channel, i) => ({
  bitOffset: 32 * i, bitLength: 31, channelType: channel | 0xC0, samplePosition: [0, 0, 0, 0],
  sampleLower: 0xBF800000 | 0, sampleUpper: 0x3F800000,
}));
c.levels = [];
for (let k = 0; k < 2; ++k) {
  const n = 4 >> k;
  const values = new Float32Array(6 * n * n * 4);
  for (let s = 0; s < 6; ++s)
    for (let y = 0; y < n; ++y)
      for (let x = 0; x < n; ++x) {
        const t = ((s * n + y) * n + x) * 4;
        values.set([1 + s + 0.125 * x, 2 + 0.0625 * y, 3 + 10 * k, 0.5], t);
      }
  const bytes = new Uint8Array(values.buffer);
  c.levels.push({ levelData: bytes, uncompressedByteLength: bytes.byteLength });
}
c.keyValue = { KTXorientation: 'rd', KTXwriter: 'ktx-parse (ibl test)' };
writeFileSync(out, ktx.write(c));
