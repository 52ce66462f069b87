// One colour per robot, the same in the legend, the map, the trajectories and the plots. Robots are
// coloured by their rank among the ids known (sorted), so a team keeps its colours between refreshes.

const COLOURS = [
  '#e6194b', '#3cb44b', '#4363d8', '#f58231', '#911eb4', '#42d4f4', '#f032e6', '#bfef45',
  '#fabed4', '#469990', '#dcbeff', '#9a6324', '#fffac8', '#800000', '#aaffc3', '#808000',
];

export class Palette {
  constructor() {
    this.ids = [];
  }

  /** Sets the robots known (any order); colours follow the sorted ids. */
  setRobots(ids) {
    this.ids = [...new Set(ids.map(Number))].sort((a, b) => a - b);
  }

  /** The CSS colour of a robot (a fixed grey for an id not in the list). */
  colour(id) {
    const rank = this.ids.indexOf(Number(id));
    if (rank < 0) return '#9e9e9e';
    return COLOURS[rank % COLOURS.length];
  }
}
