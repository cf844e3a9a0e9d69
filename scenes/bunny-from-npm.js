// Regenerates scenes/bunny.obj from the npm package `bunny` (public domain):
//   npm install bunny@1.0.1 && node scenes/bunny-from-npm.js
// Positions become `v` lines, cells (0-based) become 1-based `f` lines.
const b = require("bunny");
let o = "# The Stanford bunny (npm package `bunny`, " + require("bunny/package.json").version +
  "), converted once by the command in README.\n# " + b.positions.length + " vertices, " + b.cells.length + " triangles.\n";
for (const p of b.positions) o += "v " + p.join(" ") + "\n";
for (const c of b.cells) o += "f " + c.map((i) => i + 1).join(" ") + "\n";
require("fs").writeFileSync(__dirname + "/bunny.obj", o);
