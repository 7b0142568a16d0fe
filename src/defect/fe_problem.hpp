#pragma once
/// FE problems of the plated-defect model: element properties on the FE grid, the distal end fully
/// fixed, and the gait load on the proximal bone end face.
///
/// Load transfer: the paper couples the proximal end face rigidly to a reference point carrying the
/// force and moment. Here it is a distributing coupling instead: nodal forces on the proximal cortical
/// end face, f_i = w_i (a + b (x_i - c_x) + c (y_i - c_y)) e_z, with w_i the face area carried by node i
/// (each cortical site's area h^2 shared among its element face's four corner nodes bilinearly) and c
/// the face centroid. a, b, c are solved so the forces are statically equivalent to the axial force
/// and the moment about the centroid exactly (a linear traction, as Navier's beam theory gives far
/// from the end). It leaves the end face free to warp, which a rigid coupling would not; the option
/// Coupling::kStiffCap stiffens the last millimetres of the bone so that the face stays plane, which
/// brackets the difference (the two agree away from the end, by Saint-Venant's principle).
#include <array>
#include <cstddef>
#include <vector>

#include "core/violation.hpp"
#include "defect/defect_model.hpp"
#include "defect/materials.hpp"
#include "fem/problem.hpp"

namespace fgs::defect {

/// Nodes of the proximal end face and the cortical area each carries.
struct FaceNodes {
  std::vector<std::size_t> nodes;   ///< flat node indices on the element grid (fem::node_index)
  std::vector<double> area_mm2;     ///< area carried by each node [mm^2], same length
  std::array<double, 2> centroid_mm{0, 0};  ///< area centroid (x, y) [mm]
  double z_mm = 0.0;                ///< plane of the face [mm]
  double area_total_mm2 = 0.0;
};

/// The proximal cortical end face on the element grid lattice.coarsened(fe_factor): cortical sites of
/// the last bone layer, on the element plane at or above the proximal end (ceil(proximal_end_k / f)).
FaceNodes proximal_face(const DefectModel& model, int fe_factor);

/// Nodal forces (3 per node of `elements`) of the distributing coupling for `load` on `face`: total
/// force (0, 0, -axial_N) and moment moment_Nmm * unit(moment_axis) about the face centroid. Throws
/// std::invalid_argument for an empty face, or a moment on a face with no bending stiffness (all nodes
/// on one line).
std::vector<double> coupling_forces(const core::Grid3& elements, const FaceNodes& face, const LoadSpec& load);

/// How the proximal end face takes the load.
enum class Coupling {
  kDistributing,  ///< the linear nodal forces above on the bone as it is (default)
  kStiffCap,      ///< the same forces, with the last cap_length_mm of bone made cap_stiffness_factor
                  ///< times stiffer, so the end face stays plane, as under the paper's rigid coupling
};

/// Options of the end-face coupling; validate() returns the first rule broken.
struct CouplingOptions {
  Coupling kind = Coupling::kDistributing;
  double cap_length_mm = 2.0;          ///< length of the stiffened end of the bone, > 0
  double cap_stiffness_factor = 100.0;  ///< Young's modulus multiplier in the cap, >= 1
  core::Violation validate() const;
};

/// The elastic problem: elements from `props` (grid must be model.lattice.coarsened(fe_factor); throws
/// std::invalid_argument otherwise), every node of the plane z = 0 fixed in x, y and z, the coupling
/// forces of model.spec.load on the proximal face.
fem::ElasticProblem make_elastic_problem(const DefectModel& model, int fe_factor, const ElementProperties& props,
                                         const CouplingOptions& coupling = {});

/// The poroelastic problem: the elastic problem plus the fluid properties of `props`, and p = 0 on the
/// free tissue surface: nodes shared by a permeable element (k > 0) and a void element.
fem::PoroelasticProblem make_poroelastic_problem(const DefectModel& model, int fe_factor,
                                                 const ElementProperties& props, double ramp_time_s = 1.0,
                                                 int time_steps = 4, const CouplingOptions& coupling = {});

}  // namespace fgs::defect
