// Jest test sequencer that runs test files in the order qprio printed to order.txt (one path per
// line, relative to the working directory); files qprio does not know run last, in Jest's order.
// Use: jest --runInBand --testSequencer=./deploy/ci/jest-qprio-sequencer.js
const Sequencer = require('@jest/test-sequencer').default;
const fs = require('fs');
const path = require('path');

class QprioSequencer extends Sequencer {
  async sort(tests) {
    const file = process.env.QPRIO_ORDER_FILE || 'order.txt';
    const order = fs.existsSync(file) ? fs.readFileSync(file, 'utf8').split('\n').filter(Boolean) : [];
    const rank = new Map(order.map((entry, index) => [path.resolve(entry), index]));
    const position = (test) => (rank.has(test.path) ? rank.get(test.path) : order.length);
    const fallback = await super.sort(tests);
    const original = new Map(fallback.map((test, index) => [test.path, index]));
    return [...fallback].sort((a, b) => position(a) - position(b) || original.get(a.path) - original.get(b.path));
  }
}

module.exports = QprioSequencer;
