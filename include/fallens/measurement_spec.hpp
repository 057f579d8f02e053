#pragma once
// Which measurements a scene asks for, with their settings (paper II C, DESIGN 2).
// A measurement that is not enabled is neither computed nor stored.
#include <vector>

namespace fallens {

struct PackingSpec {  // packing fraction against height, relative to close packing (Fig. 4)
  bool enabled = false;
  std::vector<double> times{0.0, 0.02, 0.04, 0.06, 0.08};  // s
  double bin_height = 2.0;  // in units of d
  friend bool operator==(const PackingSpec&, const PackingSpec&) = default;
};

struct PressureSpec {  // wall pressure per wall and segment (Fig. 5) and its time series
  bool enabled = false;
  double segment_layers = 6.0;                       // segment height in lattice layers
  double window = 0.01;                              // s, the paper's Delta t
  std::vector<double> profile_times{0.02, 0.04, 0.06, 0.08};  // s, ends of the windows
  double series_dt = 1e-4;                           // s, sampling of the series (spectra input)
  friend bool operator==(const PressureSpec&, const PressureSpec&) = default;
};

struct TopSpec {  // top of the pile h_top(t) and bottom of the lowest block
  bool enabled = false;
  double dt = 5e-4;  // s
  friend bool operator==(const TopSpec&, const TopSpec&) = default;
};

struct CrackSpec {  // blocks, cracks and sub-pile accelerations
  bool enabled = false;
  double dt = 1e-3;               // s between block analyses
  double bin_height = 1.0;        // in units of d
  double bond_gap = 0.2;          // in units of d: particles closer than d + bond_gap d are bonded
                                  // into one block (a block is a bonded cluster of >= one row)
  double min_gap = 1.0;           // in units of d: cross pairs within this of the closest one
                                  // define a crack interface (height and width)
  friend bool operator==(const CrackSpec&, const CrackSpec&) = default;
};

struct EnergySpec {  // kinetic, rotational, potential, dissipated and the balance residual
  bool enabled = false;
  double dt = 1e-3;  // s
  friend bool operator==(const EnergySpec&, const EnergySpec&) = default;
};

struct SnapshotSpec {  // particle positions and velocities at chosen times (Fig. 3)
  bool enabled = false;
  std::vector<double> times{0.0, 0.02, 0.04, 0.06, 0.08};  // s
  friend bool operator==(const SnapshotSpec&, const SnapshotSpec&) = default;
};

struct MeasurementSpec {
  PackingSpec packing;
  PressureSpec pressure;
  TopSpec top;
  CrackSpec cracks;
  EnergySpec energy;
  SnapshotSpec snapshots;
  friend bool operator==(const MeasurementSpec&, const MeasurementSpec&) = default;
};

}  // namespace fallens
