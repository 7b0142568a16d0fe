#pragma once
/// Cell types, tissue (matrix) types and the mechano-regulation rules of the lattice regeneration
/// model (mechanobiology.md section 2; the source paper's Tables 2 and 3).
#include <cstdint>
#include <string_view>

namespace fgs::abm {

/// The cell occupying one lattice site (one cell per 0.1 mm site).
enum class Cell : std::uint8_t {
  kNone = 0,                ///< empty site
  kMsc = 1,                 ///< mesenchymal stromal (progenitor) cell
  kFibroblast = 2,
  kChondrocyte = 3,
  kImmatureOsteoblast = 4,
  kMatureOsteoblast = 5,
};
/// Number of Cell values (kNone included).
inline constexpr int kNumCellTypes = 6;

/// The matrix of one tissue site. Empty and MSC sites count as granulation tissue.
enum class Tissue : std::uint8_t {
  kGranulation = 0,
  kFibrous = 1,
  kCartilage = 2,
  kImmatureBone = 3,
  kMatureBone = 4,
};
/// Number of Tissue values.
inline constexpr int kNumTissueTypes = 5;

/// The outcome that a stimulus favours (Table 3).
enum class Phenotype : std::uint8_t {
  kResorption = 0,    ///< S <= 0.01
  kMatureBone = 1,    ///< 0.01 < S <= 0.53
  kImmatureBone = 2,  ///< 0.53 < S <= 1
  kCartilage = 3,     ///< 1 < S <= 3
  kFibrous = 4,       ///< S > 3
};

/// Scaling constants of the stimulus S = gamma / a + v / b.
inline constexpr double kShearStrainScale = 0.0375;      ///< a [-]
inline constexpr double kFluidVelocityScale_mm_s = 0.003;  ///< b [mm/s]

/// Mechano-regulation stimulus S = gamma_oct / 0.0375 + v / 0.003 (dimensionless).
/// gamma_oct: octahedral shear strain [-]; fluid_velocity_mm_per_s: interstitial fluid speed [mm/s].
double stimulus(double gamma_oct, double fluid_velocity_mm_per_s);

/// The Table 3 band of stimulus S (bounds inclusive above: S = 0.53 is mature bone).
Phenotype phenotype_for(double stimulus);

/// The matrix laid down by a cell (kNone and kMsc: granulation).
inline Tissue matrix_of(Cell cell) {
  constexpr Tissue kMatrix[kNumCellTypes] = {Tissue::kGranulation, Tissue::kGranulation,
                                             Tissue::kFibrous,     Tissue::kCartilage,
                                             Tissue::kImmatureBone, Tissue::kMatureBone};
  return std::uint8_t(cell) < kNumCellTypes ? kMatrix[std::uint8_t(cell)] : Tissue::kGranulation;
}

/// The cell type that phenotype p turns MSCs into (kResorption: kNone, nothing is favoured).
Cell favoured_cell(Phenotype p);

/// True for fibroblasts, chondrocytes and both osteoblasts.
inline bool is_differentiated(Cell c) { return c >= Cell::kFibroblast; }
/// True for immature and mature osteoblasts.
inline bool is_osteoblast(Cell c) {
  return c == Cell::kImmatureOsteoblast || c == Cell::kMatureOsteoblast;
}

/// Lower-case names for output: "none", "msc", "fibroblast", ...
std::string_view to_string(Cell c);
/// "granulation", "fibrous", "cartilage", "immature_bone", "mature_bone".
std::string_view to_string(Tissue t);
/// "resorption", "mature_bone", "immature_bone", "cartilage", "fibrous".
std::string_view to_string(Phenotype p);

}  // namespace fgs::abm
