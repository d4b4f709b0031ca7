// An independent KTX 2 reader for the tests: parses FILE with the npm
// package ktx-parse (scripts/setup.sh installs it), prints what it read as
// one JSON object and writes each level's bytes to OUT_DIR/level<k>.bin.
// Usage: node ktx2_dump.mjs KTX_PARSE_MODULE FILE OUT_DIR
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';

const [modulePath, file, outDir] = process.argv.slice(2);
const { read } = await import(pathToFileURL(modulePath).href);
const container = read(new Uint8Array(readFileSync(file)));
const text = (v) => (typeof v === 'string' ? v : new TextDecoder().decode(v).replace(/\0+$/, ''));
const keyValue = {};
for (const [k, v] of Object.entries(container.keyValue)) keyValue[k] = text(v);
const dfd = container.dataFormatDescriptor[0];
container.levels.forEach((level, k) => writeFileSync(join(outDir, `level${k}.bin`), level.levelData));
process.stdout.write(JSON.stringify({
  vkFormat: container.vkFormat,
  typeSize: container.typeSize,
  pixelWidth: container.pixelWidth,
  pixelHeight: container.pixelHeight,
  pixelDepth: container.pixelDepth,
  layerCount: container.layerCount,
  faceCount: container.faceCount,
  levelCount: container.levelCount,
  supercompressionScheme: container.supercompressionScheme,
  levels: container.levels.map((l) => ({ byteLength: l.levelData.byteLength, uncompressedByteLength: l.uncompressedByteLength })),
  dfd: {
    vendorId: dfd.vendorId,
    descriptorType: dfd.descriptorType,
    versionNumber: dfd.versionNumber,
    colorModel: dfd.colorModel,
    colorPrimaries: dfd.colorPrimaries,
    transferFunction: dfd.transferFunction,
    flags: dfd.flags,
    texelBlockDimension: dfd.texelBlockDimension,
    bytesPlane: dfd.bytesPlane,
    samples: dfd.samples.map((s) => ({
      bitOffset: s.bitOffset, bitLength: s.bitLength, channelType: s.channelType,
      sampleLower: s.sampleLower >>> 0, sampleUpper: s.sampleUpper >>> 0,
    })),
  },
  keyValue,
}) + '\n');
