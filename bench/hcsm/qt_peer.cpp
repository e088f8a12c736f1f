// Qt 6 SCXML as the benchmark peer: QScxmlStateMachine::fromFile, submitEvent + processEvents.
#include <QCoreApplication>
#include <QScxmlStateMachine>
#include <QStringList>
#include <algorithm>
#include <memory>

#include "peer.hpp"

namespace kestrel::hcsm::bench {
namespace {

std::unique_ptr<QCoreApplication> g_app;  // the one Qt application object of the benchmark program

class QtPeer : public Peer {
 public:
  explicit QtPeer(QScxmlStateMachine* m) : m_(m) {
    m_->start();
    QCoreApplication::processEvents();
  }
  ~QtPeer() override { delete m_; }
  void send(const char* event) override {
    m_->submitEvent(QString::fromLatin1(event));
    QCoreApplication::processEvents();
  }
  std::string configuration() override {
    QStringList l = m_->activeStateNames(false);
    l.sort();
    return l.join(',').toStdString();
  }

 private:
  QScxmlStateMachine* m_;
};

}  // namespace

void init_qt(int& argc, char** argv) { g_app = std::make_unique<QCoreApplication>(argc, argv); }
void shutdown_qt() { g_app.reset(); }

std::unique_ptr<Peer> make_qt_peer(const std::string& file) {
  QScxmlStateMachine* m = QScxmlStateMachine::fromFile(QString::fromStdString(file));
  if (!m || !m->parseErrors().isEmpty()) {
    delete m;
    return nullptr;
  }
  return std::make_unique<QtPeer>(m);
}

const char* qt_version() { return qVersion(); }

}  // namespace kestrel::hcsm::bench
