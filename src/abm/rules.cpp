#include "abm/rules.hpp"

namespace fgs::abm {

double stimulus(double gamma_oct, double fluid_velocity_mm_per_s) {
  return gamma_oct / kShearStrainScale + fluid_velocity_mm_per_s / kFluidVelocityScale_mm_s;
}

Phenotype phenotype_for(double s) {
  if (s <= 0.01) return Phenotype::kResorption;
  if (s <= 0.53) return Phenotype::kMatureBone;
  if (s <= 1.0) return Phenotype::kImmatureBone;
  if (s <= 3.0) return Phenotype::kCartilage;
  return Phenotype::kFibrous;
}

Cell favoured_cell(Phenotype p) {
  switch (p) {
    case Phenotype::kMatureBone: return Cell::kMatureOsteoblast;
    case Phenotype::kImmatureBone: return Cell::kImmatureOsteoblast;
    case Phenotype::kCartilage: return Cell::kChondrocyte;
    case Phenotype::kFibrous: return Cell::kFibroblast;
    default: return Cell::kNone;
  }
}

std::string_view to_string(Cell c) {
  switch (c) {
    case Cell::kNone: return "none";
    case Cell::kMsc: return "msc";
    case Cell::kFibroblast: return "fibroblast";
    case Cell::kChondrocyte: return "chondrocyte";
    case Cell::kImmatureOsteoblast: return "immature_osteoblast";
    case Cell::kMatureOsteoblast: return "mature_osteoblast";
  }
  return "unknown";
}

std::string_view to_string(Tissue t) {
  switch (t) {
    case Tissue::kGranulation: return "granulation";
    case Tissue::kFibrous: return "fibrous";
    case Tissue::kCartilage: return "cartilage";
    case Tissue::kImmatureBone: return "immature_bone";
    case Tissue::kMatureBone: return "mature_bone";
  }
  return "unknown";
}

std::string_view to_string(Phenotype p) {
  switch (p) {
    case Phenotype::kResorption: return "resorption";
    case Phenotype::kMatureBone: return "mature_bone";
    case Phenotype::kImmatureBone: return "immature_bone";
    case Phenotype::kCartilage: return "cartilage";
    case Phenotype::kFibrous: return "fibrous";
  }
  return "unknown";
}

}  // namespace fgs::abm
