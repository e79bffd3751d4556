// ONNX Runtime (CPU, MLAS) as the engine's peer: one ONNX model of tools/export_onnx.py, batch 1,
// random inputs of the engine's shapes, warm-up then FRAMES timed runs one by one.
//   node bench/onnxruntime_peer.js MODEL.onnx THREADS FRAMES   -> one JSON line: p50, p99, mean ms
// Needs onnxruntime-node on NODE_PATH (bench/compare_peers.sh installs it: npm install
// --ignore-scripts onnxruntime-node@1.30.0; the CPU runtime ships in the package).
'use strict';
const ort = require('onnxruntime-node');

async function main() {
  const [model, threadsArg, framesArg] = process.argv.slice(2);
  if (!model || !threadsArg) {
    console.error('usage: node bench/onnxruntime_peer.js MODEL.onnx THREADS [FRAMES]');
    process.exit(2);
  }
  const threads = Number(threadsArg), frames = Number(framesArg || 100);
  const session = await ort.InferenceSession.create(model, {
    intraOpNumThreads: threads, interOpNumThreads: 1, executionMode: 'sequential',
    graphOptimizationLevel: 'all',
  });
  const feeds = {};
  for (const name of session.inputNames) {
    const dims = name === 'scans' ? [1, 2, 3601] : [1, 6, 128, 416];
    const data = new Float32Array(dims.reduce((a, b) => a * b, 1));
    for (let i = 0; i < data.length; ++i) data[i] = name === 'scans' ? 80 * Math.random() : 255 * Math.random();
    feeds[name] = new ort.Tensor('float32', data, dims);
  }
  for (let i = 0; i < 10; ++i) await session.run(feeds);
  const ms = [];
  for (let i = 0; i < frames; ++i) {
    const t0 = process.hrtime.bigint();
    await session.run(feeds);
    ms.push(Number(process.hrtime.bigint() - t0) / 1e6);
  }
  const sorted = [...ms].sort((a, b) => a - b);
  const q = (p) => sorted[Math.min(sorted.length - 1, Math.floor(p * sorted.length))];
  console.log(JSON.stringify({runtime: `onnxruntime-node ${require('onnxruntime-node/package.json').version}`,
    threads, frames, p50_ms: q(0.5), p99_ms: q(0.99), mean_ms: ms.reduce((a, b) => a + b, 0) / ms.length}));
}
main().catch((e) => { console.error(`onnxruntime_peer: ${e.message}`); process.exit(1); });
