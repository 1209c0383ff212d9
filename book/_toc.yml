format: jb-book
root: index
parts:
  - caption: About this book
    chapters:
      - file: status
      - file: ledger
      - file: chapters/reproducing
  - caption: "Ohsawa: geometric kinematic control of the Sphero"
    chapters:
      - file: chapters/ohsawa_notation
      - file: chapters/ohsawa_kinematics
      - file: chapters/ohsawa_geometry
      - file: chapters/ohsawa_optimal
      - file: chapters/ohsawa_optimal_gait
  - caption: "Putkaradze & Rogers: the rolling ball with moving masses"
    chapters:
      - file: chapters/pr_notation
      - file: chapters/pr_overview
      - file: chapters/pr_dynamics
      - file: chapters/pr_paths
      - file: chapters/pr_disk_control
      - file: chapters/pr_disk_maneuver
      - file: chapters/pr_ball_control
      - file: chapters/pr_obstacle_avoidance
      - file: chapters/pr_obstacle_branches
      - file: chapters/pr_obstacle_sweeps
      - file: chapters/pr_appendix_a
  - caption: "Fiori: the yoke-pendulum robot on Lie groups"
    chapters:
      - file: chapters/fiori_notation
      - file: chapters/fiori_overview
      - file: chapters/fiori_lagrangian
      - file: chapters/fiori_equations
      - file: chapters/fiori_integrators
      - file: chapters/fiori_simulations
      - file: chapters/fiori_optimal
  - caption: Across the papers
    chapters:
      - file: chapters/second_order
  - caption: Appendices
    chapters:
      - file: errata
      - file: chapters/benchmarks
      - file: api
      - file: bibliography
