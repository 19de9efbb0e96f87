#include "datasets/session.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/model_file.h"
#include "datasets/provenance.h"
#include "datasets/schema.h"
#include "tests/small_plan.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::brushlab::test::Rng;
using ::brushlab::test::TempDir;

void ExpectPlansEqual(const Plan& a, const Plan& b) {
  EXPECT_EQ(a.grid.inclinations_deg, b.grid.inclinations_deg);
  EXPECT_EQ(a.grid.pressures_mm, b.grid.pressures_mm);
  ASSERT_EQ(a.strokes.size(), b.strokes.size());
  for (std::size_t i = 0; i < a.strokes.size(); ++i) {
    const PlannedStroke &x = a.strokes[i], &y = b.strokes[i];
    EXPECT_EQ(x.stroke, y.stroke);
    EXPECT_EQ(x.inclination_deg, y.inclination_deg);
    EXPECT_EQ(x.pressure_mm, y.pressure_mm);
    EXPECT_EQ(x.sheet, y.sheet);
    EXPECT_EQ(x.x_mm, y.x_mm);
    EXPECT_EQ(x.y_mm, y.y_mm);
    EXPECT_EQ(x.direction_deg, y.direction_deg);
    EXPECT_EQ(x.length_mm, y.length_mm);
  }
  ASSERT_EQ(a.sheets.size(), b.sheets.size());
  for (std::size_t k = 0; k < a.sheets.size(); ++k) {
    EXPECT_EQ(a.sheets[k].width_mm, b.sheets[k].width_mm);
    EXPECT_EQ(a.sheets[k].height_mm, b.sheets[k].height_mm);
    EXPECT_EQ(a.sheets[k].dictionary, b.sheets[k].dictionary);
    ASSERT_EQ(a.sheets[k].markers.size(), b.sheets[k].markers.size());
    for (std::size_t i = 0; i < a.sheets[k].markers.size(); ++i) {
      EXPECT_EQ(a.sheets[k].markers[i].id, b.sheets[k].markers[i].id);
      EXPECT_EQ(a.sheets[k].markers[i].x_mm, b.sheets[k].markers[i].x_mm);
      EXPECT_EQ(a.sheets[k].markers[i].y_mm, b.sheets[k].markers[i].y_mm);
      EXPECT_EQ(a.sheets[k].markers[i].size_mm, b.sheets[k].markers[i].size_mm);
    }
  }
  // Layout attributes come back by name (HDF5 lists attributes by name).
  std::map<std::string, double> la(a.layout.begin(), a.layout.end());
  std::map<std::string, double> lb(b.layout.begin(), b.layout.end());
  EXPECT_EQ(la, lb);
}

TEST(Session, CreateThenReadMetadataAndPlan) {
  TempDir dir;
  const std::string path = dir.File("s.h5");
  SessionMetadata metadata;
  metadata.operator_name = "林 (Lam)";
  metadata.brush = "wolf hair";
  metadata.paper = "xuan";
  metadata.ink = "bottled";
  metadata.notes = "first";
  const Plan plan = test::SmallTwoSheetPlan();
  const SessionMetadata made = CreateSessionFile(path, metadata, plan);
  EXPECT_EQ(made.session_id.size(), 36u);

  const h5::File file = OpenSessionFile(path);
  const SessionMetadata back = ReadSessionMetadata(file);
  EXPECT_EQ(back.session_id, made.session_id);
  EXPECT_EQ(back.operator_name, metadata.operator_name);
  EXPECT_EQ(back.brush, metadata.brush);
  EXPECT_EQ(back.paper, metadata.paper);
  EXPECT_EQ(back.ink, metadata.ink);
  EXPECT_EQ(back.notes, metadata.notes);
  EXPECT_EQ(back.created_utc, made.created_utc);
  EXPECT_EQ(back.software_version.rfind("brushlab ", 0), 0u);
  ExpectPlansEqual(ReadPlan(file), plan);
  EXPECT_TRUE(ValidateFile(path).IsValid()) << ValidateFile(path).issues.front().ToString();
}

TEST(Session, PhotosTopViewsAndFootprintsRoundTrip) {
  TempDir dir;
  const std::string path = dir.File("s.h5");
  const Plan plan = test::SmallTwoSheetPlan();
  CreateSessionFile(path, {}, plan);
  const std::size_t n = plan.strokes.size();

  RawPhoto photo;
  photo.sheet = 1;
  photo.file_name = "sheet1.jpg";
  photo.mime_type = "image/jpeg";
  std::uniform_int_distribution<int> byte(0, 255);
  for (int i = 0; i < 5000; ++i) photo.bytes.push_back(static_cast<std::uint8_t>(byte(Rng())));

  TopView view;
  view.sheet = 1;
  view.px_per_mm = 10;
  view.image.height = 300;
  view.image.width = 257;
  view.image.channels = 3;
  for (std::uint64_t i = 0; i < 300 * 257 * 3; ++i) {
    view.image.pixels.push_back(static_cast<std::uint8_t>(byte(Rng())));
  }

  AutoFootprints automatic;
  std::normal_distribution<double> noise(0.0, 3.0);
  for (std::size_t i = 0; i < n * 16; ++i) automatic.vertices_mm.push_back(noise(Rng()));
  for (std::size_t k = 0; k < 16; ++k) {
    automatic.vertices_mm[2 * 16 + k] = std::numeric_limits<double>::quiet_NaN();
  }
  for (std::size_t i = 0; i < n; ++i) {
    automatic.quality.push_back(i == 2 ? std::numeric_limits<double>::quiet_NaN() : 0.1 * i);
    automatic.flags.push_back(i == 2 ? 4u : 0u);
  }
  automatic.flag_names = {"low_contrast", "touching", "missing"};

  FinalFootprints final_footprints;
  final_footprints.vertices_mm = automatic.vertices_mm;
  final_footprints.source = {FootprintSource::kAuto,     FootprintSource::kCorrected,
                             FootprintSource::kMissing,  FootprintSource::kRejected,
                             FootprintSource::kAuto,     FootprintSource::kAuto};
  {
    SessionWriter writer(path);
    writer.Commit([&](h5::File& file) {
      EXPECT_EQ(AddRawPhoto(file, photo), 0);
      WriteTopView(file, view);
      WriteAutoFootprints(file, automatic);
      WriteFinalFootprints(file, final_footprints);
    });
  }
  const h5::File file = OpenSessionFile(path);
  const RawPhoto photo_back = ReadRawPhoto(file, 0);
  EXPECT_EQ(photo_back.bytes, photo.bytes);
  EXPECT_EQ(photo_back.sha256, Sha256Hex(photo.bytes.data(), photo.bytes.size()));
  EXPECT_EQ(photo_back.mime_type, "image/jpeg");
  EXPECT_EQ(photo_back.file_name, "sheet1.jpg");
  EXPECT_EQ(photo_back.sheet, 1);
  EXPECT_FALSE(photo_back.imported_utc.empty());
  EXPECT_THROW(ReadRawPhoto(file, 1), Error);

  const auto view_back = ReadTopView(file, 1);
  ASSERT_TRUE(view_back.has_value());
  EXPECT_EQ(view_back->image.pixels, view.image.pixels);
  EXPECT_EQ(view_back->image.height, 300u);
  EXPECT_EQ(view_back->image.width, 257u);
  EXPECT_EQ(view_back->image.channels, 3u);
  EXPECT_EQ(view_back->px_per_mm, 10.0);
  EXPECT_FALSE(ReadTopView(file, 0).has_value());

  const auto auto_back = ReadAutoFootprints(file);
  ASSERT_TRUE(auto_back.has_value());
  ASSERT_EQ(auto_back->vertices_mm.size(), automatic.vertices_mm.size());
  for (std::size_t i = 0; i < automatic.vertices_mm.size(); ++i) {
    if (std::isnan(automatic.vertices_mm[i])) {
      EXPECT_TRUE(std::isnan(auto_back->vertices_mm[i]));
    } else {
      EXPECT_EQ(auto_back->vertices_mm[i], automatic.vertices_mm[i]);
    }
  }
  EXPECT_EQ(auto_back->flags, automatic.flags);
  EXPECT_EQ(auto_back->flag_names, automatic.flag_names);
  EXPECT_TRUE(std::isnan(auto_back->quality[2]));
  EXPECT_EQ(auto_back->quality[3], automatic.quality[3]);

  const auto final_back = ReadFinalFootprints(file);
  ASSERT_TRUE(final_back.has_value());
  EXPECT_EQ(final_back->source, final_footprints.source);

  const ValidationReport report = ValidateFile(path);
  EXPECT_TRUE(report.IsValid());
  EXPECT_EQ(report.NumWarnings(), 0) << "every object written must be in the schema";
}

TEST(Session, ContentHashFollowsDataNotTimestamps) {
  TempDir dir;
  const Plan plan = test::SmallTwoSheetPlan();
  CreateSessionFile(dir.File("a.h5"), {}, plan);
  SessionMetadata other;
  other.operator_name = "someone else";
  CreateSessionFile(dir.File("b.h5"), other, plan);
  const auto hash = [](const std::string& p) {
    return OpenSessionFile(p).GetStringAttribute("content_sha256");
  };
  EXPECT_EQ(hash(dir.File("a.h5")), hash(dir.File("b.h5")));

  Plan changed = plan;
  changed.strokes[3].x_mm += 1e-9;
  CreateSessionFile(dir.File("c.h5"), {}, changed);
  EXPECT_NE(hash(dir.File("a.h5")), hash(dir.File("c.h5")));
  EXPECT_EQ(hash(dir.File("a.h5")), ComputeContentHash(OpenSessionFile(dir.File("a.h5"))));
}

TEST(Session, FailedCommitLeavesThePreviousVersion) {
  TempDir dir;
  const std::string path = dir.File("s.h5");
  CreateSessionFile(path, {}, test::SmallTwoSheetPlan());
  const auto before = ReadFileBytes(path);
  SessionWriter writer(path);
  EXPECT_THROW(writer.Commit([](h5::File& file) {
    WriteAutoFootprints(file, AutoFootprints{});
    throw Error("the edit failed half way");
  }),
               Error);
  EXPECT_EQ(ReadFileBytes(path), before);
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos)
        << entry.path();
  }
}

// A run commits its record at every stroke, the program unchanged: the file
// grows by the strokes' states, not by a copy of the program each time; a
// changed program is stored.
TEST(Session, CommitsOfARunDoNotGrowTheFileByTheProgram) {
  TempDir dir;
  const std::string path = dir.File("s.h5");
  CreateSessionFile(path, {}, test::SmallTwoSheetPlan());
  AcquisitionRecord record;
  for (int i = 0; i < 4000; ++i) {
    record.program.push_back({"G1 X" + std::to_string(i) + ".125 Y" + std::to_string(i % 300) + ".5 F1200", i / 40,
                              i % 40 == 39});
  }
  record.strokes.resize(100);
  SessionWriter writer(path);
  writer.Commit([&](h5::File& file) { WriteAcquisition(file, record); });
  const auto first = std::filesystem::file_size(path);
  for (std::size_t s = 0; s < 30; ++s) {
    record.strokes[s].state = StrokeState::kCompleted;
    record.strokes[s].run = 0;
    writer.Commit([&](h5::File& file) { WriteAcquisition(file, record); });
  }
  // The program alone is about 0.1 MB: 30 copies of it would triple the file.
  EXPECT_LT(std::filesystem::file_size(path), first + first / 2);
  record.program[7].text = "G1 X7.5 Y0 F900";
  writer.Commit([&](h5::File& file) { WriteAcquisition(file, record); });
  const std::optional<AcquisitionRecord> read = ReadAcquisition(OpenSessionFile(path));
  ASSERT_TRUE(read.has_value());
  ASSERT_EQ(read->program.size(), record.program.size());
  for (std::size_t i = 0; i < record.program.size(); ++i) {
    EXPECT_EQ(read->program[i].text, record.program[i].text);
    EXPECT_EQ(read->program[i].stroke, record.program[i].stroke);
    EXPECT_EQ(read->program[i].ends_stroke, record.program[i].ends_stroke);
  }
  EXPECT_EQ(read->NumCompleted(), 30u);
}

TEST(Session, NeverOverwritesOnCreate) {
  TempDir dir;
  const std::string path = dir.File("s.h5");
  CreateSessionFile(path, {}, test::SmallTwoSheetPlan());
  const auto before = ReadFileBytes(path);
  try {
    CreateSessionFile(path, {}, test::SmallTwoSheetPlan());
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("exists already"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadFileBytes(path), before);
}

TEST(ModelFile, RoundTrip) {
  TempDir dir;
  const std::string path = dir.File("m.h5");
  ModelFileData model;
  model.brush = "wolf";
  model.order_d = 2;
  model.order_theta = 3;
  std::normal_distribution<double> normal;
  for (std::size_t i = 0; i < 16 * model.num_terms(); ++i) model.coefficients.push_back(normal(Rng()));
  model.pressure_min_mm = 1;
  model.pressure_max_mm = 15;
  model.inclination_min_deg = 5;
  model.inclination_max_deg = 50;
  model.training = {{"id-a", "hash-a", "a.h5", 150}, {"id-b", "hash-b", "b.h5", 148}};
  for (int i = 0; i < 16; ++i) model.rms_mm.push_back(0.01 * i);
  model.rank = 12;
  model.condition_number = 42.5;
  model.footprints = 298;
  WriteModelFile(path, model);
  const ModelFileData back = ReadModelFile(path);
  EXPECT_EQ(back.coefficients, model.coefficients);
  EXPECT_EQ(back.order_d, 2);
  EXPECT_EQ(back.order_theta, 3);
  EXPECT_EQ(back.pressure_max_mm, 15);
  EXPECT_EQ(back.inclination_min_deg, 5);
  ASSERT_EQ(back.training.size(), 2u);
  EXPECT_EQ(back.training[1].session_id, "id-b");
  EXPECT_EQ(back.training[1].content_sha256, "hash-b");
  EXPECT_EQ(back.training[1].footprints, 148);
  EXPECT_EQ(back.rms_mm, model.rms_mm);
  EXPECT_EQ(back.rank, 12);
  EXPECT_EQ(back.condition_number, 42.5);
  EXPECT_EQ(back.footprints, 298);
  EXPECT_EQ(back.brush, "wolf");
  EXPECT_EQ(back.model_id.size(), 36u);
  const ValidationReport report = ValidateFile(path);
  EXPECT_TRUE(report.IsValid());
  EXPECT_EQ(report.NumWarnings(), 0);
  EXPECT_EQ(report.kind, FileKind::kModel);

  EXPECT_THROW(WriteModelFile(path, model), Error);  // no silent overwrite
  model.brush = "replaced";
  WriteModelFile(path, model, /*replace=*/true);
  EXPECT_EQ(ReadModelFile(path).brush, "replaced");
  // A model file is not a session, and the other way round.
  EXPECT_THROW(OpenSessionFile(path), Error);
}

}  // namespace
}  // namespace brushlab
