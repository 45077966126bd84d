// primo::arm — the scene: what the arm can touch.
//
// File format (plant/scene/table.scene is the default): one statement per
// line, '#' starts a comment, tokens separated by blanks, SI units (m, kg,
// rad, N/m, N s/m). Statements:
//
//   gravity X Y Z                      world gravity (default 0 0 -9.81, |g| <= 100)
//   robot   [pos X Y Z] [rpy R P Y]    pose of the robot's root link
//   contact [mu M] [stiffness K] [damping C] [max N]
//                                      defaults for every object; max = contact
//                                      points per colliding pair (1..16)
//   table     NAME size X Y Z pos X Y Z [rpy R P Y] [mu M] [stiffness K] [damping C]
//                                      a static box (fixed to the world)
//   workpiece NAME size X Y Z pos X Y Z mass KG [rpy ..] [mu ..] [stiffness ..] [damping ..]
//                                      a free box body (uniform density)
//   workpiece NAME size X Y Z pos X Y Z kinematic [rpy ..] [mu ..] ...
//                                      a kinematic box: moved only by a conveyor,
//                                      contact forces do not move it (no mass)
//   conveyor  NAME size X Y Z pos X Y Z carries PIECE dir DX DY DZ travel L
//             [speed V] [ramp T] [rpy ..] [mu ..] [stiffness ..] [damping ..]
//                                      a static box (the belt) that moves the
//                                      kinematic workpiece PIECE (declared before)
//                                      along the unit vector dir by at most L m,
//                                      at V m/s (default 0.02) after a sin^2 ramp
//                                      of T s (default 0.5); at most one conveyor
//
// Contacts are spring-dampers: stiffness K (N/m) and damping C (N s/m) map to
// ODE's ERP = hK/(hK+C), CFM = 1/(hK+C) at step h. A pair uses the smaller mu,
// the smaller stiffness and the larger damping of the two objects (the tool
// has the contact defaults). NAMEs are unique; at most 16 tables and 16
// workpieces. Errors read "FILE:LINE: table 'top': key 'size' needs 3 numbers".
#pragma once

#include "arm/model.hpp"

#include <string>
#include <vector>

namespace primo::arm {

struct ContactParams {
	double mu = 0.8;
	double stiffness_n_m = 2e5;
	double damping_n_s_m = 500;
};

struct SceneBox {
	std::string name;
	int line = 0;
	bool is_static = true;  ///< table, conveyor belt: true; workpiece: false
	bool kinematic = false; ///< a workpiece moved by a conveyor (mass_kg unused)
	Vec3 size{0, 0, 0};
	Pose pose;
	double mass_kg = 0;     ///< workpiece only
	ContactParams contact;
};

/// The conveyor: the belt is the static box `belt`, the kinematic workpiece
/// `piece` travels from its scene pose along dir (unit vector) by up to travel_m.
struct SceneConveyor {
	bool present = false;
	std::string name;
	int line = 0;
	int belt = -1, piece = -1;  ///< indices into Scene::boxes
	Vec3 dir{1, 0, 0};
	double travel_m = 0;
	double speed_m_s = 0.02;
	double ramp_s = 0.5;
};

struct Scene {
	Vec3 gravity{0, 0, -9.81};
	Pose robot;
	ContactParams contact;  ///< defaults (and the tool's own)
	int max_contacts = 4;   ///< per colliding pair
	std::vector<SceneBox> boxes;
	SceneConveyor conveyor;

	int box_index(const std::string &n) const; ///< -1 if absent
};

constexpr int kSceneMaxBoxesPerKind = 16;
constexpr int kSceneMaxContacts = 16;

Scene parse_scene_string(const std::string &text, const std::string &source_name);
Scene parse_scene_file(const std::string &path);

} // namespace primo::arm
